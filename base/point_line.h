#pragma once
/// The line format of `vertiport geometry-distances`: "x y z" in metres.

#include <Eigen/Core>

#include <string>

namespace vp::io {

/// Points farther than this from the origin (m) are rejected: the vertiport is metres wide, and
/// squared distances of coordinates >= 1e155 m overflow to inf.
constexpr double kMaxPointCoordinate = 1e6;

/// Parses "x y z": three finite numbers within kMaxPointCoordinate m, nothing else on the line.
/// Throws ConfigError "<source>: line N: <what>, got '<text>'" otherwise.
Eigen::Vector3d ParsePointLine(const std::string& line, long line_no, const std::string& source);

}  // namespace vp::io
