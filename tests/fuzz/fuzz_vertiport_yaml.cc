// Vertiport structure YAML reader: a structure or a ConfigError, nothing else.
#include "geometry/vertiport_structure.h"
#include "tests/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vp::fuzz::WriteInput(data, size, ".yaml");
  try {
    const vp::geometry::VertiportStructure s = vp::geometry::VertiportStructure::Load(path);
    // A loaded structure must answer queries with a valid component.
    const auto d = s.PointDistance({0.0, 0.0, 1.0});
    if (d.component < 0 || d.component >= static_cast<int>(s.components().size())) std::abort();
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
