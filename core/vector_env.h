#pragma once
/// Many environments side by side, stepped together, for batched training and evaluation.
/// Environment e plays episodes e, e + N, e + 2N, ... of the seed, so the set of episodes does
/// not depend on how fast each environment finishes.

#include "core/observation.h"
#include "core/simulator.h"

#include <vector>

namespace vp::core {

class VectorEnv {
 public:
  VectorEnv(const Model& model, std::uint64_t seed, int num_envs);

  int size() const { return static_cast<int>(states_.size()); }
  const Model& model() const { return *model_; }
  const EpisodeState& state(int e) const { return states_[e]; }
  const StepResult& result(int e) const { return results_[e]; }
  /// actions[e] holds one command per UAV of environment e.
  std::vector<std::vector<Vec3>>& actions() { return actions_; }

  /// Steps every environment; one that finished is reset to its next episode right after
  /// its final step (result(e).done tells which did). Returns the number of env steps done.
  int Step();
  /// Observation of all active UAVs of all environments, agents in environment order.
  /// agent_env()[a] is the environment of agent row a.
  void BuildObservations(Observation* out, std::vector<int>* agent_env) const;
  /// Episodes completed so far over all environments.
  std::int64_t episodes_done() const { return episodes_done_; }

 private:
  const Model* model_;
  std::uint64_t seed_;
  std::vector<EpisodeState> states_;
  std::vector<StepResult> results_;
  std::vector<std::vector<Vec3>> actions_;
  std::int64_t episodes_done_ = 0;
};

}  // namespace vp::core
