// Training config YAML reader.
#include "learning/trainer.h"
#include "tests/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vp::fuzz::WriteInput(data, size, ".yaml");
  try {
    const vp::learning::TrainConfig c = vp::learning::LoadTrainConfig(path);
    if (!(c.adam_beta1 >= 0 && c.adam_beta1 < 1 && c.adam_beta2 >= 0 && c.adam_beta2 < 1)) std::abort();
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
