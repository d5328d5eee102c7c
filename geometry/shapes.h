#pragma once
/// Primitive shapes of the vertiport world. World frame: metres, z up, vertiport at the origin.

#include <Eigen/Core>

namespace vp::geometry {

using Vec3 = Eigen::Vector3d;

/// A solid capped cylinder of any axis orientation.
struct Cylinder {
  Vec3 center = Vec3::Zero();     ///< centre of the axis segment, m
  Vec3 axis = Vec3::UnitZ();      ///< unit direction of the axis
  double radius = 0.0;            ///< m, > 0
  double length = 0.0;            ///< full length along the axis (cap to cap), m, > 0

  double half_length() const { return 0.5 * length; }
};

/// A solid sphere (UAVs and NCEs).
struct Sphere {
  Vec3 center = Vec3::Zero();  ///< m
  double radius = 0.0;         ///< m, >= 0 (0 is a point)
};

}  // namespace vp::geometry
