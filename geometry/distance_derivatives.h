#pragma once
/// Second-order distance queries: the signed distance from a point to a solid with its exact
/// gradient and Hessian with respect to the point (what the safety layer's NLP needs). One
/// function per shape, as closed_form.h has one distance function per shape.

#include "geometry/shapes.h"

#include <Eigen/Core>

namespace vp::geometry {

using Mat3 = Eigen::Matrix3d;

/// Signed distance with its derivatives with respect to the query point.
struct DistanceDerivatives {
  double distance = 0.0;         ///< m, negative inside
  Vec3 gradient = Vec3::Zero();  ///< unit outward normal of the nearest feature
  Mat3 hessian = Mat3::Zero();   ///< 1/m
};

/// Signed distance from a point to a capped cylinder (the kernel's closed form) with its exact
/// gradient and Hessian with respect to the point. The distance is C^1 outside the solid; the
/// Hessian jumps across the side/rim/cap boundaries and is the one-sided value there.
///   side: d = rho - r,          H = t t^T / rho               (t: tangential unit vector)
///   cap:  d = |a| - l/2,        H = 0
///   rim:  d = |(ea, er)|,       H = m m^T / d + er / (d rho) t t^T  (m: in-plane, normal to n)
/// Inside the solid the nearer of the cap plane and the side wall applies (cap: H = 0); a point
/// equidistant to both uses the cap, as PointCylinderDistance does.
DistanceDerivatives CylinderDistanceDerivatives(const Vec3& y, const Cylinder& cylinder);

}  // namespace vp::geometry
