#include "base/point_line.h"

#include "base/config_reader.h"

#include <cmath>
#include <sstream>

namespace vp::io {

Eigen::Vector3d ParsePointLine(const std::string& line, long line_no, const std::string& source) {
  std::istringstream in(line);
  double x = 0.0, y = 0.0, z = 0.0;
  std::string extra;
  const bool parsed = bool(in >> x >> y >> z) && !(in >> extra);
  // Written so that NaN fails too.
  const bool in_range = std::abs(x) <= kMaxPointCoordinate && std::abs(y) <= kMaxPointCoordinate &&
                        std::abs(z) <= kMaxPointCoordinate;
  if (!parsed || !in_range) {
    throw ConfigError(source + ": line " + std::to_string(line_no) +
                      ": expected three numbers 'x y z' within 1e6 m of the origin, got '" +
                      line.substr(0, 200) + (line.size() > 200 ? "...'" : "'"));
  }
  return {x, y, z};
}

}  // namespace vp::io
