#pragma once
/// PPO-GAE training of the DREAM (DeepSet) and NNO policies, with an optional behaviour-cloning
/// warm start from demonstrations. No torch in this header.

#include "core/controller.h"
#include "base/config_reader.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace vp::learning {

/// Table I hyperparameters as defaults; every field can be set in a YAML file (`--config`).
struct TrainConfig {
  std::string algo = "dream";        ///< dream | nno
  std::string pooling = "mean";      ///< DeepSet pooling: mean | sum | max
  int nno_k = 5;                     ///< NNO: nearest entities kept
  double sensing_range = 3.0;        ///< m, observation range used in training and stored
  int hidden1 = 128, hidden2 = 256, embedding = 10;
  double init_log_std = -0.5;
  /// Observe and act in the destination's quadrant frame (NetConfig::canonical_frame).
  bool canonical_frame = false;
  /// NNO: a presence flag per slot (NetConfig::nno_presence).
  bool nno_presence = false;

  int episodes_per_iteration = 8;    ///< rollout = this many complete episodes
  int epochs = 4;                    ///< PPO epochs per rollout
  int minibatch = 64;                ///< agent samples per gradient step (Table I)
  double learning_rate = 3e-4;
  double adam_beta1 = 0.9, adam_beta2 = 0.999;  ///< Table I
  double gamma = 0.99;               ///< Table I
  double gae_lambda = 0.95;          ///< [choice]
  double clip = 0.2;                 ///< Table I
  double entropy_coef = 0.01;        ///< Table I
  double value_coef = 0.5;
  double max_grad_norm = 0.5;
  double reward_scale = 0.01;        ///< rewards are multiplied by this for learning only
  /// Then divided by the running std of the discounted return and clipped to +-reward_clip
  /// (SB3 VecNormalize, CleanRL NormalizeReward): one scale whatever the reward's units.
  bool normalize_returns = false;
  double reward_clip = 10.0;
  /// Missions cut by the 500-step horizon are bootstrapped with the critic's value of the
  /// state reached (the observation has no clock); false: treated as terminal (value 0).
  bool bootstrap_timeouts = false;
  double value_clip = 0.0;           ///< clip the value change to +-this per update (0: off)
  /// Stop an update after an epoch whose mean approx KL exceeds this, or at a minibatch whose
  /// KL exceeds 1.5x it (0: never stop early).
  double target_kl = 0.0;
  std::string lr_schedule = "constant";  ///< constant | linear (to lr_final_fraction at --steps)
  double lr_final_fraction = 0.0;
  /// The entropy bonus, linear from entropy_coef down to this fraction of it over the same
  /// horizon as the learning rate (1: constant, the paper's Table I).
  double entropy_final_fraction = 1.0;
  /// Env steps over which the linear schedules run (0: the --steps budget), so a longer run
  /// can keep a shorter run's schedule and only add steps at the final values.
  long long schedule_steps = 0;
  double log_std_min = -5.0, log_std_max = 1.0;  ///< bounds of the state-independent log std
  /// Cores to train on: rollout forwards and minibatch gradients are split into this many
  /// shards of one thread each (learning/data_parallel.h); results depend on it, not on timing.
  int threads = 2;

  int checkpoint_every = 1;          ///< iterations between checkpoints
  /// Every this many iterations also keep snapshots/policy_<env steps>.pt (0: never), for
  /// choosing a policy on validation episodes afterwards (`vertiport run` on another seed).
  int snapshot_every = 0;

  int bc_epochs = 10;                ///< behaviour cloning passes over the demonstrations
  int bc_minibatch = 256;
  double bc_learning_rate = 1e-3;

  /// DAgger after the warm start (needs an expert controller): each round flies
  /// dagger_episodes with the policy in control (the expert's action applied with probability
  /// beta, halved every round), labels every visited state with the expert's action, and
  /// retrains on all data so far for dagger_epochs.
  int dagger_rounds = 0;
  int dagger_episodes = 40;
  int dagger_epochs = 4;
  double dagger_beta = 0.5;

  /// PPO iterations at the start in which only the critic learns (the actor of a cloned
  /// policy is kept until the value function can judge it).
  int critic_warmup_iterations = 0;

  /// Reverse curriculum for PPO rollouts (training only; validation and evaluation fly the
  /// scenario's missions). While it is on, each UAV starts within the current radius of its
  /// destination (ScenarioConfig::start_radius). The radius starts at curriculum_radius (m,
  /// 0: off), is multiplied by curriculum_growth after every iteration whose success rate
  /// reaches curriculum_success, and once it exceeds curriculum_full_radius the rollouts fly
  /// the scenario's own missions for the rest of the run.
  double curriculum_radius = 0.0;
  double curriculum_growth = 1.25;
  double curriculum_success = 0.5;
  double curriculum_full_radius = 5.0;
  /// Whenever the rollouts fly the scenario's missions (after the curriculum, or without
  /// one), this fraction of each iteration's episodes still starts within
  /// curriculum_full_radius of the destinations, so the final approaches the curriculum
  /// taught keep being practised.
  double curriculum_keep = 0.0;

  /// Worlds drawn per episode (density training): each PPO rollout and DAgger episode flies
  /// the scenario with its UAV count drawn uniformly from [uavs_min, uavs_max] and its NCE
  /// count from [nces_min, nces_max], from a generator of its own seeded by the world's seed
  /// and the episode index. uavs_max 0 / nces_max -1: the scenario's count. DAgger's expert
  /// then labels states of worlds it was not built for: fine for the stateless `potential`;
  /// an `ompl:` expert keeps the base scenario's planner and is untested there.
  int uavs_min = 0, uavs_max = 0;
  int nces_min = -1, nces_max = -1;

  /// Keep the input normalisation fixed during PPO. Set it after a warm start: the statistics
  /// of the expert's states are what the cloned actor was fitted to, and re-fitting them to a
  /// worse policy's rollouts shifts every input and degrades the actor.
  bool freeze_normalizer = false;
};

/// Reads a training config file; unknown keys and bad values throw io::ConfigError.
TrainConfig LoadTrainConfig(const std::string& path);

/// Throws io::ConfigError ("uavs_max/nces_max: ...") if the largest world that `config` draws
/// (uavs_max, nces_max) is not one `model`'s vertiport holds (pads, region-A points): checked
/// before training, not at the episode that first draws it. No-op without drawn worlds.
void CheckDrawnWorldsFit(const TrainConfig& config, const core::Model& model);

struct TrainRequest {
  std::string scenario;
  std::int64_t env_steps = 1000000;  ///< stop after this many environment steps
  std::uint64_t seed = 1;
  std::string out_dir;
  bool resume = false;
  bool force = false;                ///< without resume: replace another run's files in out_dir
  std::string bc_demos;              ///< demonstrations file for a warm start ("" = none)
  std::string init_policy;           ///< policy file whose weights start training ("" = none)
  bool progress = true;              ///< one progress line per iteration on stderr
  core::Controller* expert = nullptr; ///< labels states for DAgger (not owned)
};

struct TrainOutcome {
  std::int64_t env_steps = 0;
  std::int64_t agent_steps = 0;
  int iterations = 0;
  double wall_time_s = 0.0;
  bool diverged = false;
  std::string policy_path;
};

/// Trains (or resumes) into out_dir: checkpoint/, learning_curve.csv, policy.pt.
TrainOutcome Train(const TrainConfig& config, const TrainRequest& request);

/// One world a trainer gathers experience in: its scenario's model, the seed of its episodes,
/// the expert that labels its states for DAgger and the demonstrations of its warm start.
struct TrainWorld {
  const core::Model* model = nullptr;   ///< not owned
  std::uint64_t seed = 1;
  core::Controller* expert = nullptr;   ///< not owned; null: no DAgger in this world
  std::string bc_demos;                 ///< "" = none
};

/// A policy's learned state as flat buffers, for federated averaging: every parameter in the
/// net's registration order (log std included), and the input normaliser's running statistics.
struct PolicyParameters {
  struct Moments {
    std::vector<double> mean, var;  ///< per feature
    double count = 0.0;             ///< samples the statistics summarise
  };
  std::vector<float> weights;
  Moments ego, entities;
};

/// What one PPO iteration did.
struct IterationReport {
  std::int64_t env_steps = 0, agent_steps = 0;  ///< of this iteration
  double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;
  /// Per world: bytes of the observations, actions and rewards gathered (what uploading this
  /// experience to a central trainer would cost).
  std::vector<std::int64_t> experience_bytes;
  bool diverged = false;  ///< non-finite loss or parameters: the iteration was not counted
};

/// The trainer as an object that is stepped from outside: the federated clients' local
/// trainer, and the engine of Train(). Several worlds: every iteration's rollout holds
/// episodes_per_iteration episodes of each (training on the union of their data).
class LocalTrainer {
 public:
  /// Builds the net (torch seeded with `seed`, or the weights of `init_policy`) and optimisers.
  LocalTrainer(const TrainConfig& config, std::vector<TrainWorld> worlds, std::uint64_t seed,
               const std::string& init_policy = "");
  ~LocalTrainer();
  LocalTrainer(const LocalTrainer&) = delete;
  LocalTrainer& operator=(const LocalTrainer&) = delete;

  /// Behaviour cloning on the worlds' demonstrations, then config.dagger_rounds DAgger rounds
  /// (each flies dagger_episodes in every world that has an expert). Progress on stderr.
  void WarmStart(bool progress);
  /// One PPO iteration: rollout, normaliser update, GAE, update.
  IterationReport Iterate();
  /// One more DAgger round (after the warm start's): flies dagger_episodes in every world with
  /// an expert, adds the labelled states to the data kept so far (and, unless
  /// freeze_normalizer, to the input statistics) and refits for dagger_epochs. agent_steps: the
  /// states labelled.
  IterationReport DaggerIterate();

  PolicyParameters Parameters() const;
  /// Throws std::invalid_argument if the buffers do not fit this net.
  void SetParameters(const PolicyParameters& p);
  /// Successful missions / missions over episodes [first, first + count) of `seed` in `model`,
  /// flown with the policy's mean action (as `dream:`/`nno:` controllers fly).
  double ValidationSuccess(const core::Model& model, std::uint64_t seed, std::int64_t first, int count);

  /// The checkpoint's files (model, optimisers, counters and generator) as name -> bytes.
  std::vector<std::pair<std::string, std::string>> SaveState() const;
  /// Restores SaveState's files; bad ones throw io::ConfigError naming `where`.
  void LoadState(const std::vector<std::pair<std::string, std::string>>& files, const std::string& where);
  /// The policy file's bytes (what SavePolicy writes).
  std::string PolicyFileBytes() const;

  int iteration() const;
  std::int64_t env_steps() const;
  std::int64_t agent_steps() const;

 private:
  friend TrainOutcome Train(const TrainConfig& config, const TrainRequest& request);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vp::learning
