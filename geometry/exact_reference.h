#pragma once
/// CGAL exact-arithmetic ground truth for the closed form. CGAL headers stay inside
/// exact_reference.cc; only validation and tests link vp::geometry_exact.
///
/// Inputs are the double values as given (exactly representable rationals); the axis need not
/// be exactly unit length: it is normalised exactly. Region classification (inside, side, cap,
/// rim) uses exact predicates, the distance is an exact algebraic number rounded to double once.

#include "geometry/shapes.h"

namespace vp::geometry {

struct ExactPointCylinder {
  double signed_distance = 0.0;  ///< exact value rounded to the nearest double, m
  /// Exact verdict of `max(0, signed distance) <= threshold` (threshold taken exactly).
  bool within_threshold = false;
};

/// `threshold` is compared exactly (e.g. sphere radius + delta, summed exactly).
ExactPointCylinder ExactPointCylinderDistance(const Vec3& p, const Cylinder& cylinder,
                                              double radius, double delta);

/// Exact sphere-sphere centre distance rounded to double, and exact verdict of
/// |a - b| <= ra + rb + delta.
ExactPointCylinder ExactSphereSphere(const Vec3& a, const Vec3& b, double ra, double rb,
                                     double delta);

}  // namespace vp::geometry
