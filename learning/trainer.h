#pragma once
/// PPO-GAE training of the DREAM (DeepSet) and NNO policies, with an optional behaviour-cloning
/// and DAgger warm start: the trainer that composes the rollout (rollout.h), the update
/// (ppo.h), imitation (behaviour_cloning.h) and checkpoints (checkpoint.h). No torch in this
/// header.

#include "core/controller.h"
#include "learning/train_config.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace vp::learning {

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
  /// For the policy's provenance (provenance.h): the training config's name and the commit of
  /// the binary that trains.
  std::string recipe = "defaults";
  std::string commit = "unknown";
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
