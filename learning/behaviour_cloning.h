#pragma once
/// Behaviour-cloning warm start: regress the policy mean onto expert actions (the actions the
/// expert applied, inside the a_max ball) from demonstrations recorded by `vertiport demos`.
/// Internal to learning/ (includes torch).

#include "core/controller.h"
#include "core/observation.h"
#include "base/rng.h"
#include "learning/policy_net.h"
#include "learning/train_config.h"

#include <string>
#include <vector>

namespace vp::learning {

/// Demonstrations as one observation row per sample plus the expert's applied action.
struct DemoSet {
  core::Observation obs;
  std::vector<float> actions;  ///< 3 per sample, m/s^2
  std::size_t size() const { return actions.size() / 3; }
};

/// Reads a demonstrations file (core/demonstrations.h format) keeping only the entities
/// within `sensing_range` so the observation matches what the policy will see.
DemoSet LoadDemoSet(const std::string& path, double sensing_range);

/// Appends the samples of `more` to `data`.
void AppendDemoSet(const DemoSet& more, DemoSet* data);

struct BcReport {
  std::int64_t samples = 0;
  double first_loss = 0.0, last_loss = 0.0;  ///< mean squared action error, first/last epoch
  double wall_time_s = 0.0;
};

/// Fits the normaliser on the demonstrations, then trains the actor mean for
/// config.bc_epochs epochs (Adam, config.bc_learning_rate, config.bc_minibatch).
BcReport BehaviourClone(PolicyNet& net, const DemoSet& demos, const TrainConfig& config,
                        core::Rng* rng, bool update_normalizer = true);

struct DaggerReport {
  std::int64_t samples = 0;    ///< states labelled this round
  std::int64_t env_steps = 0;  ///< environment steps flown this round
  std::int64_t missions = 0;   ///< UAV missions flown this round
  std::int64_t successes = 0;  ///< of them, successful
  double success_rate() const { return missions > 0 ? double(successes) / missions : 0.0; }
};

/// One DAgger round: flies episodes [first, first + count) of `seed` with the policy's mean
/// action (the expert's with probability beta per step and UAV), the expert shadowing every
/// step so its own state (routes) follows the flown trajectory; appends each visited state
/// with the expert's action (projected onto the a_max ball) to `data`.
DaggerReport DaggerRound(const core::Model& model, PolicyNet& net, core::Controller* expert,
                         std::uint64_t seed, std::int64_t first, int count, double beta,
                         core::Rng* rng, DemoSet* data);

}  // namespace vp::learning
