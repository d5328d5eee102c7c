#include "geometry/distance_derivatives.h"

#include "geometry/closed_form.h"

#include <algorithm>
#include <cmath>

namespace vp::geometry {
namespace {

// Projector onto the plane normal to both the axis and the radial direction (the tangential
// direction t t^T), the curvature term of the distance to a circle or an infinite cylinder.
Mat3 TangentialProjector(const Vec3& axis, const Vec3& radial) {
  return Mat3::Identity() - axis * axis.transpose() - radial * radial.transpose();
}

}  // namespace

DistanceDerivatives CylinderDistanceDerivatives(const Vec3& y, const Cylinder& cylinder) {
  const CylinderCoordinates cc = ToCylinderCoordinates(y, cylinder);
  const Vec3& u = cylinder.axis;
  const Vec3& e = cc.radial_direction;
  const double rho = cc.radial;
  const double side = cc.axial >= 0.0 ? 1.0 : -1.0;
  const double out_axial = std::abs(cc.axial) - cylinder.half_length();
  const double out_radial = rho - cylinder.radius;

  DistanceDerivatives out;
  out.distance = PointCylinderSignedDistance(y, cylinder);
  // On the axis (rho = 0) the side curvature is undefined; it only occurs deep inside a solid
  // whose radius exceeds its half length, where the constraint is violated anyway.
  const bool curved = rho > 1e-12;
  if (out_axial <= 0.0 && out_radial <= 0.0) {
    // Inside: the nearer of cap plane (flat) and side wall (curved) decides.
    if (out_axial >= out_radial) {
      out.gradient = side * u;
    } else {
      out.gradient = e;
      if (curved) out.hessian = TangentialProjector(u, e) / rho;
    }
    return out;
  }
  const double ea = std::max(0.0, out_axial);
  const double er = std::max(0.0, out_radial);
  if (er == 0.0) {  // cap region: distance to a plane
    out.gradient = side * u;
  } else if (ea == 0.0) {  // side region: distance to an infinite cylinder
    out.gradient = e;
    out.hessian = TangentialProjector(u, e) / rho;
  } else {  // rim region: distance to the rim circle
    const double d = std::hypot(ea, er);
    out.gradient = (side * ea * u + er * e) / d;
    const Vec3 m = (side * er * u - ea * e) / d;
    out.hessian = m * m.transpose() / d + (er / (d * rho)) * TangentialProjector(u, e);
  }
  return out;
}

}  // namespace vp::geometry
