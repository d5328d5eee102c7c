// Demonstrations reader: a data set of finite values or a ConfigError.
#include "core/demonstrations.h"
#include "tests/fuzz/fuzz_file.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vp::fuzz::WriteInput(data, size, ".bin");
  try {
    const vp::core::Demonstrations d = vp::core::ReadDemonstrations(path);
    for (float x : d.obs.ego) if (!std::isfinite(x)) std::abort();
    for (float x : d.obs.entities) if (!std::isfinite(x)) std::abort();
    for (float x : d.actions) if (!std::isfinite(x)) std::abort();
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
