#pragma once
/// The training configuration: every key of a `train --config` YAML file, declared once in the
/// table of train_config.cc (name, bounds, unit, meaning), which drives the YAML reader, its
/// validation, `vertiport params train` and the docs' table. Defaults are the paper's Table I
/// where it gives one. No torch in this header.

#include "base/param_table.h"
#include "core/scenario.h"

#include <string>
#include <vector>

namespace vp::learning {

/// Field meanings: the table in train_config.cc (`vertiport params --markdown train`).
struct TrainConfig {
  // Network.
  std::string algo = "dream";
  std::string pooling = "mean";
  int nno_k = 5;
  double sensing_range = 3.0;
  int hidden1 = 128, hidden2 = 256, embedding = 10;
  double init_log_std = -0.5;
  bool canonical_frame = false;
  bool nno_presence = false;

  // PPO.
  int episodes_per_iteration = 8;
  int epochs = 4;
  int minibatch = 64;
  double learning_rate = 3e-4;
  double adam_beta1 = 0.9, adam_beta2 = 0.999;
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip = 0.2;
  double entropy_coef = 0.01;
  double value_coef = 0.5;
  double max_grad_norm = 0.5;
  double reward_scale = 0.01;
  bool normalize_returns = false;
  double reward_clip = 10.0;
  bool bootstrap_timeouts = false;
  double value_clip = 0.0;
  double target_kl = 0.0;
  std::string lr_schedule = "constant";
  double lr_final_fraction = 0.0;
  double entropy_final_fraction = 1.0;
  long long schedule_steps = 0;
  double log_std_min = -5.0, log_std_max = 1.0;
  int threads = 2;
  int critic_warmup_iterations = 0;
  bool freeze_normalizer = false;

  // Files.
  int checkpoint_every = 1;
  int snapshot_every = 0;

  // Imitation: behaviour cloning, then DAgger.
  int bc_epochs = 10;
  int bc_minibatch = 256;
  double bc_learning_rate = 1e-3;
  int dagger_rounds = 0;
  int dagger_episodes = 40;
  int dagger_epochs = 4;
  double dagger_beta = 0.5;

  // Reverse curriculum of the PPO rollouts.
  double curriculum_radius = 0.0;
  double curriculum_growth = 1.25;
  double curriculum_success = 0.5;
  double curriculum_full_radius = 5.0;
  double curriculum_keep = 0.0;

  // Worlds drawn per episode.
  int uavs_min = 0, uavs_max = 0;
  int nces_min = -1, nces_max = -1;

  /// Whether the rollouts draw their UAV or NCE counts per episode.
  bool DrawsWorlds() const { return uavs_max > 0 || nces_max >= 0; }
};

/// The table of every training key, in the order the docs list them.
const std::vector<io::Param<TrainConfig>>& TrainParams();

/// Reads a training config file; unknown keys and bad values throw io::ConfigError
/// "<file>: <field>: value <v> <rule>".
TrainConfig LoadTrainConfig(const std::string& path);

/// Throws io::ConfigError ("<field>: value <v> <rule>") for a config built in code that the
/// file reader would refuse.
void ValidateTrainConfig(const TrainConfig& config);

/// Throws io::ConfigError ("uavs_max/nces_max: ...") if the largest world that `config` draws
/// (uavs_max, nces_max) is not one `model`'s vertiport holds (pads, region-A points): checked
/// before training, not at the episode that first draws it. No-op without drawn worlds.
void CheckDrawnWorldsFit(const TrainConfig& config, const core::Model& model);

}  // namespace vp::learning
