// Scenario YAML reader (and the Model checks behind it): any bytes give a model or a
// ConfigError, never a crash, a sanitizer report or another exception.
#include "core/scenario.h"
#include "tests/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vp::fuzz::WriteInput(data, size, ".yaml");
  try {
    // Relative `vertiport:` paths resolve next to the input in /tmp: point it at the real file.
    vp::core::ScenarioConfig c = vp::core::LoadScenarioConfig(path);
    (void)c;
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
