// Policy loader (learning/policy_net.cc LoadPolicy): a policy that runs a forward pass, or a
// ConfigError (no LibTorch error, no crash, no huge allocation). Finite weights may still
// overflow to inf: not checked here.
//
// Each input is loaded as given, which exercises the zip container checks; a mutated byte
// inside a record almost always fails its CRC-32 there. So that mutations also reach what lies
// behind (the pickle reader of learning/policy_file.cc, the architecture record, the tensor
// checks), an input whose stored records fail their CRC is loaded a second time with those
// CRCs recomputed. Seeds: tests/fuzz/corpus/fuzz_policy, written by make_policy_corpus.
#include "learning/policy_net.h"
#include "tests/fuzz/fuzz_file.h"
#include "tests/fuzz/zip_crc.h"

#include <string>

namespace {

void Load(const std::uint8_t* data, std::size_t size) {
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
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] { torch::set_num_threads(1); return true; }();
  (void)once;
  Load(data, size);
  std::string repaired(reinterpret_cast<const char*>(data), size);
  if (vp::fuzz::RepairStoredCrcs(&repaired)) {
    Load(reinterpret_cast<const std::uint8_t*>(repaired.data()), repaired.size());
  }
  return 0;
}
