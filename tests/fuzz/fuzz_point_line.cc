// The `geometry-distances` line parser and the structure query behind it.
#include "base/point_line.h"
#include "geometry/vertiport_structure.h"
#include "tests/fuzz/fuzz_file.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  try {
    const Eigen::Vector3d p = vp::io::ParsePointLine(line, 1, "stdin");
    if (!(p.cwiseAbs().maxCoeff() <= vp::io::kMaxPointCoordinate)) std::abort();
  } catch (const vp::io::ConfigError& e) {
    vp::fuzz::CheckMessage(e);
  }
  return 0;
}
