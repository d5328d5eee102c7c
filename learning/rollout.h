#pragma once
/// Rollouts of the stochastic policy for PPO: complete episodes flown side by side, every
/// agent's samples chained in time order (internal to learning/; includes torch).

#include "base/rng.h"
#include "core/observation.h"
#include "core/scenario.h"
#include "learning/policy_net.h"

#include <chrono>
#include <cstdint>
#include <vector>

namespace vp::learning {

/// Agent samples of one rollout, in time order.
struct Rollout {
  core::Observation obs;           ///< one agent row per sample
  std::vector<float> actions;      ///< 3 per sample: the Gaussian sample u (before projection)
  std::vector<float> logp, value, reward;
  std::vector<std::uint8_t> done;  ///< the agent's mission ended with this step
  std::vector<int> next;           ///< next sample of the same agent, -1 if none
  std::vector<float> bootstrap;    ///< value after a chain cut by the horizon, else 0
  std::vector<float> advantage, returns;
  std::vector<double> episode_reward;
  std::int64_t missions = 0, successes = 0, collisions = 0, timeouts = 0;
  std::int64_t env_steps = 0;
  std::size_t size() const { return logp.size(); }
  /// No samples, episodes or counts.
  bool empty() const { return size() == 0 && episode_reward.empty() && missions == 0 && env_steps == 0; }
  /// Empty again, the buffers' capacity kept.
  void Clear();
};

/// Appends `part`, collected on its own (its sample indices start at 0), to `into`: samples,
/// observations and episode counts, with `next` moved by the samples already in `into`. An
/// empty `into` takes `part`'s buffers instead of a copy (and leaves `part` its own).
void AppendRollout(Rollout&& part, Rollout* into);

/// Wall time spent in each phase of training, s (summed over iterations), to show where the
/// next bottleneck is.
struct PhaseTimes {
  double simulate = 0.0;  ///< core::Step of the rollout's environments
  double observe = 0.0;   ///< building the agents' observations
  double infer = 0.0;     ///< the rollout's batched forward passes, action sampling, log-probabilities
  // With rollouts flown in parts side by side, their wall time is shared out over simulate,
  // observe and infer in the parts' own proportions.
  double forward = 0.0;   ///< PPO update: forward pass and loss
  double backward = 0.0;  ///< PPO update: backward pass
  double optimise = 0.0;  ///< PPO update: the shards' gradients summed, clipped, Adam's step
  std::int64_t agents = 0, entities = 0;  ///< rollout agent rows and the entities they saw
  double Total() const { return simulate + observe + infer + forward + backward + optimise; }
};

using PhaseClock = std::chrono::steady_clock;

/// Seconds since `since`; moves *t to now (consecutive phases share one clock reading).
inline double Seconds(PhaseClock::time_point since, PhaseClock::time_point* t) {
  *t = PhaseClock::now();
  return std::chrono::duration<double>(*t - since).count();
}

/// The command a policy's action `a` (m/s^2) becomes: scaled onto the ball of radius a_max
/// when it lies outside (what `dream:`/`nno:` controllers apply).
void ProjectAction(float* a, double a_max);

/// Plays episodes [first, first + count) of `seed` in `model` to completion with the
/// stochastic policy (action noise from `rng`), side by side in a VectorEnv that stops each
/// environment after its episode, and appends their samples to `out`.
void CollectRollout(const core::Model& model, PolicyNet& net, std::uint64_t seed, std::int64_t first,
                    int count, core::Rng* rng, Rollout* out, PhaseTimes* times);

/// The samples' old log-probabilities and values recomputed under the net's current input
/// normaliser, on up to `shards` threads.
void Reevaluate(PolicyNet& net, int shards, Rollout* r);

/// Successful missions / missions over episodes [first, first + count) of `seed` in `model`,
/// flown with the policy's mean action (as `dream:`/`nno:` controllers fly it).
double MeanActionSuccess(const core::Model& model, PolicyNet& net, std::uint64_t seed, std::int64_t first,
                         int count);

}  // namespace vp::learning
