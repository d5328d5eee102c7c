#include "geometry/closed_form.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace vp::geometry {

Vec3 AnyPerpendicular(const Vec3& u) {
  // Cross with the world axis least aligned with u: never degenerate.
  const Vec3 a = std::abs(u.x()) < 0.57735 ? Vec3::UnitX()
                 : std::abs(u.y()) < 0.57735 ? Vec3::UnitY()
                                              : Vec3::UnitZ();
  return u.cross(a).normalized();
}

CylinderCoordinates ToCylinderCoordinates(const Vec3& p, const Cylinder& cylinder) {
  CylinderCoordinates out;
  const Vec3 d = p - cylinder.center;
  out.axial = d.dot(cylinder.axis);
  const Vec3 radial = d - out.axial * cylinder.axis;
  out.radial = radial.norm();
  out.radial_direction = out.radial > 0.0 ? Vec3(radial / out.radial)
                                          : AnyPerpendicular(cylinder.axis);
  return out;
}

double PointCylinderSignedDistance(const Vec3& p, const Cylinder& cylinder) {
  const Vec3 d = p - cylinder.center;
  const double axial = d.dot(cylinder.axis);
  const double radial = (d - axial * cylinder.axis).norm();
  const double out_axial = std::abs(axial) - cylinder.half_length();
  const double out_radial = radial - cylinder.radius;
  if (out_axial <= 0.0 && out_radial <= 0.0) return std::max(out_axial, out_radial);
  const double ea = std::max(0.0, out_axial);
  const double er = std::max(0.0, out_radial);
  return std::sqrt(ea * ea + er * er);
}

double PointCylinderGap(const Vec3& p, const Cylinder& cylinder) {
  return std::max(0.0, PointCylinderSignedDistance(p, cylinder));
}

PointCylinderResult PointCylinderDistance(const Vec3& p, const Cylinder& cylinder) {
  const CylinderCoordinates cc = ToCylinderCoordinates(p, cylinder);
  const double h = cylinder.half_length();
  const double r = cylinder.radius;
  const double out_axial = std::abs(cc.axial) - h;
  const double out_radial = cc.radial - r;
  const double side = cc.axial >= 0.0 ? 1.0 : -1.0;

  PointCylinderResult out;
  double axial = cc.axial;
  double radial = cc.radial;
  if (out_axial <= 0.0 && out_radial <= 0.0) {
    // Inside: the nearest boundary is the nearer of the cap plane and the side wall.
    if (out_axial >= out_radial) {
      axial = side * h;
      out.feature = CylinderFeature::kCap;
    } else {
      radial = r;
      out.feature = CylinderFeature::kSide;
    }
    out.signed_distance = std::max(out_axial, out_radial);
  } else {
    const double ea = std::max(0.0, out_axial);
    const double er = std::max(0.0, out_radial);
    out.signed_distance = std::sqrt(ea * ea + er * er);
    axial = std::clamp(cc.axial, -h, h);
    radial = std::min(cc.radial, r);
    out.feature = ea > 0.0 && er > 0.0 ? CylinderFeature::kRim
                  : ea > 0.0           ? CylinderFeature::kCap
                                       : CylinderFeature::kSide;
  }
  out.nearest_point = cylinder.center + axial * cylinder.axis + radial * cc.radial_direction;
  return out;
}

DistanceResult SphereCylinderDistance(const Sphere& sphere, const Cylinder& cylinder,
                                      const DistanceRequest& request) {
  DistanceResult out;
  if (!request.enable_nearest_points) {
    const double sd = PointCylinderSignedDistance(sphere.center, cylinder);
    out.distance = sd - sphere.radius;
    out.center_gap = std::max(0.0, sd);
    return out;
  }
  const PointCylinderResult pc = PointCylinderDistance(sphere.center, cylinder);
  out.distance = pc.signed_distance - sphere.radius;
  out.center_gap = std::max(0.0, pc.signed_distance);
  out.nearest_on_shape = pc.nearest_point;
  // The sphere's nearest point lies on the line from its centre to the shape's nearest point,
  // away from the shape when the centre is outside and towards it (through it) when inside.
  Vec3 dir = pc.nearest_point - sphere.center;
  const double n = dir.norm();
  dir = n > 0.0 ? Vec3(dir / n) : Vec3(-cylinder.axis);
  if (pc.signed_distance < 0.0) dir = -dir;
  out.nearest_on_sphere = sphere.center + sphere.radius * dir;
  return out;
}

DistanceResult SphereSphereDistance(const Sphere& a, const Sphere& b,
                                    const DistanceRequest& request) {
  DistanceResult out;
  const Vec3 d = b.center - a.center;
  const double n = d.norm();
  out.distance = n - a.radius - b.radius;
  out.center_gap = std::max(0.0, n - b.radius);
  if (request.enable_nearest_points) {
    const Vec3 dir = n > 0.0 ? Vec3(d / n) : Vec3(Vec3::UnitX());
    out.nearest_on_sphere = a.center + a.radius * dir;
    out.nearest_on_shape = b.center - b.radius * dir;
  }
  return out;
}

}  // namespace vp::geometry
