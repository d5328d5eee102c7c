#include "core/vector_env.h"

namespace vp::core {

VectorEnv::VectorEnv(const Model& model, std::uint64_t seed, int num_envs, std::int64_t first_episode,
                     AfterEpisode after)
    : model_(&model), seed_(seed), after_(after), states_(num_envs), results_(num_envs), actions_(num_envs) {
  for (int e = 0; e < num_envs; ++e) {
    ResetEpisode(model, seed, first_episode + e, &states_[e]);
    actions_[e].assign(model.config().num_uavs, Vec3::Zero());
  }
}

int VectorEnv::Step() {
  const int n = size();
  int steps = 0;
  for (int e = 0; e < n; ++e) {
    if (states_[e].done) continue;  // kStop: finished and waiting
    core::Step(*model_, actions_[e], &states_[e], &results_[e]);
    ++steps;
    if (results_[e].done) {
      ++episodes_done_;
      if (after_ == AfterEpisode::kReset) ResetEpisode(*model_, seed_, states_[e].episode + n, &states_[e]);
    }
  }
  return steps;
}

bool VectorEnv::all_done() const {
  for (const EpisodeState& s : states_) {
    if (!s.done) return false;
  }
  return true;
}

void VectorEnv::BuildObservations(Observation* out, std::vector<int>* agent_env) const {
  out->Clear();
  agent_env->clear();
  AppendObservations(ObservationOptions{}, out, agent_env);
}

void VectorEnv::AppendObservations(const ObservationOptions& options, Observation* out,
                                   std::vector<int>* agent_env) const {
  for (int e = 0; e < size(); ++e) {
    const EpisodeState& s = states_[e];
    if (s.done) continue;  // kStop: no active UAV left (kReset never holds a finished episode)
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
      if (!s.uavs[i].active()) continue;
      AppendAgentObservation(*model_, s, i, out, options);
      agent_env->push_back(e);
    }
  }
}

}  // namespace vp::core
