#pragma once
/// Many environments side by side, stepped together, for batched training and evaluation.
/// Environment e plays episodes first + e, first + e + N, first + e + 2N, ... of the seed, so
/// the set of episodes does not depend on how fast each environment finishes. PPO rollouts of
/// whole episodes use the kStop mode: each environment plays its one episode and then waits.

#include "core/observation.h"
#include "core/simulator.h"

#include <vector>

namespace vp::core {

class VectorEnv {
 public:
  /// What an environment does after its episode's final step.
  enum class AfterEpisode { kReset, kStop };

  VectorEnv(const Model& model, std::uint64_t seed, int num_envs, std::int64_t first_episode = 0,
            AfterEpisode after = AfterEpisode::kReset);

  int size() const { return static_cast<int>(states_.size()); }
  const Model& model() const { return *model_; }
  const EpisodeState& state(int e) const { return states_[e]; }
  const StepResult& result(int e) const { return results_[e]; }
  /// actions[e] holds one command per UAV of environment e.
  std::vector<std::vector<Vec3>>& actions() { return actions_; }

  /// Steps every environment still playing; one that finished is reset to its next episode
  /// right after its final step (kReset; result(e).done tells which did) or left as it ended
  /// (kStop). Returns the number of env steps done.
  int Step();
  /// kStop: every environment has finished its episode.
  bool all_done() const;
  /// Observation of all active UAVs of all environments, agents in environment order.
  /// agent_env()[a] is the environment of agent row a.
  void BuildObservations(Observation* out, std::vector<int>* agent_env) const;
  /// The same rows appended to `out` and `agent_env` (a rollout that grows step by step).
  void AppendObservations(const ObservationOptions& options, Observation* out,
                          std::vector<int>* agent_env) const;
  /// Episodes completed so far over all environments.
  std::int64_t episodes_done() const { return episodes_done_; }

 private:
  const Model* model_;
  std::uint64_t seed_;
  AfterEpisode after_;
  std::vector<EpisodeState> states_;
  std::vector<StepResult> results_;
  std::vector<std::vector<Vec3>> actions_;
  std::int64_t episodes_done_ = 0;
};

}  // namespace vp::core
