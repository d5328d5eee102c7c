// Policy loader: a policy that runs a forward pass, or a ConfigError (no LibTorch error, no
// crash, no huge allocation). Finite weights may still overflow to inf: not checked here.
#include "learning/policy_net.h"
#include "tests/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] { torch::set_num_threads(1); return true; }();
  (void)once;
  const std::string path = vp::fuzz::WriteInput(data, size, ".pt");
  try {
    vp::learning::PolicyNet net = vp::learning::LoadPolicy(path, nullptr);
    vp::core::Observation obs;
    obs.Clear();
    obs.agent_uav.push_back(0);
    obs.ego.assign(vp::core::kEgoFeatures, 0.5f);
    obs.entities.assign(vp::core::kEntityFeatures, 0.25f);
    obs.entity_offset.push_back(1);
    obs.num_agents = 1;
    torch::NoGradGuard no_grad;
    const auto out = net->Forward(vp::learning::MakeBatch(obs));
    if (out.first.size(0) != 1 || out.first.size(1) != 3) std::abort();
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
