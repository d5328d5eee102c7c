#include "core/vector_env.h"

namespace vp::core {

VectorEnv::VectorEnv(const Model& model, std::uint64_t seed, int num_envs)
    : model_(&model), seed_(seed), states_(num_envs), results_(num_envs), actions_(num_envs) {
  for (int e = 0; e < num_envs; ++e) {
    ResetEpisode(model, seed, e, &states_[e]);
    actions_[e].assign(model.config().num_uavs, Vec3::Zero());
  }
}

int VectorEnv::Step() {
  const int n = size();
  for (int e = 0; e < n; ++e) {
    core::Step(*model_, actions_[e], &states_[e], &results_[e]);
    if (results_[e].done) {
      ++episodes_done_;
      ResetEpisode(*model_, seed_, states_[e].episode + n, &states_[e]);
    }
  }
  return n;
}

void VectorEnv::BuildObservations(Observation* out, std::vector<int>* agent_env) const {
  out->Clear();
  agent_env->clear();
  for (int e = 0; e < size(); ++e) {
    const EpisodeState& s = states_[e];
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
      if (!s.uavs[i].active()) continue;
      AppendAgentObservation(*model_, s, i, out);
      agent_env->push_back(e);
    }
  }
}

}  // namespace vp::core
