#pragma once
/// A trainer's checkpoint: the model, both Adam optimisers, the counters, the generator, the
/// learning curve so far and the DAgger data, as named files in a manifested directory
/// (base/manifested_directory.h: a kill at any instruction leaves the last complete checkpoint
/// named). Every file is read by our own readers with each shape and value checked: no byte of
/// a checkpoint reaches LibTorch's unpickler. Internal to learning/ (includes torch).

#include "base/manifested_directory.h"
#include "base/moments.h"
#include "base/rng.h"
#include "learning/behaviour_cloning.h"
#include "learning/data_parallel.h"
#include "learning/policy_net.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vp::learning {

/// One row of learning_curve.csv: one PPO iteration.
struct CurveRow {
  std::int64_t env_steps = 0, agent_steps = 0;
  double mean_episode_reward = 0.0;  ///< summed over the episode's UAVs, the scenario's reward
  double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;  ///< of the rollout's missions
  double start_radius = 0.0;  ///< m, the rollout's curriculum radius (0: the scenario's missions)
  double approx_kl = 0.0, clip_fraction = 0.0;  ///< means over the update's minibatches
  double explained_variance = 0.0;   ///< of the critic on the rollout, before the update
  double entropy = 0.0;              ///< of the Gaussian policy, nats
  double learning_rate = 0.0;
  int epochs = 0;                    ///< PPO epochs run (fewer than configured: KL stop)
  double wall_time_s = 0.0;          ///< since the start of training, warm start included
};

/// learning_curve.csv's text.
std::string CurveCsv(const std::vector<CurveRow>& curve);

/// The trainer's counters and schedules, saved with every checkpoint.
struct TrainerState {
  int iteration = 0;
  std::int64_t env_steps = 0, agent_steps = 0;
  double wall_time_s = 0.0;
  io::Moments return_moments;     ///< ScaleRewardsByReturnSpread's
  int dagger_rounds = 0;          ///< DAgger rounds flown (warm start and DaggerIterate)
  double curriculum_radius = 0.0; ///< m, the next rollout's start radius (0: the scenario's missions)
  std::vector<CurveRow> curve;
  /// The phases before this run's PPO, as the provenance lists them (provenance.h): the initial
  /// policy's, then behaviour cloning and DAgger.
  nlohmann::json earlier_phases = nlohmann::json::array();
};

/// What a checkpoint holds, by reference: Save reads it, Restore writes it.
struct TrainerParts {
  PolicyNet& net;
  ShardedAdam& opt;
  ShardedAdam& critic_opt;
  core::Rng& rng;
  TrainerState& state;
  DemoSet& dagger_data;  ///< demonstrations and DAgger labels so far (no file when empty)
};

/// The checkpoint's files: model.pt (the policy file's bytes), optimizer.pt,
/// critic_optimizer.pt, state.json and, with DAgger data, dagger_data.bin.
io::NamedFiles CheckpointFiles(const TrainerParts& parts);
/// The model file's name among CheckpointFiles (policy.pt holds the same bytes).
constexpr const char* kCheckpointModelFile = "model.pt";

/// Restores CheckpointFiles' files into a freshly built trainer of the same config; bad files
/// throw io::ConfigError naming `where` and the file.
void RestoreCheckpoint(const io::NamedFiles& files, const std::string& where, const TrainerParts& parts);

/// OUT/checkpoints/<iteration>/ and its manifest OUT/checkpoint.json.
io::ManifestedDirectory Checkpoints(const std::string& dir);

}  // namespace vp::learning
