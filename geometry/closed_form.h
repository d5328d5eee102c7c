#pragma once
/// Closed-form distances between spheres and capped cylinders (paper section II-A, generalised
/// to any axis as in SPEC section 2). This is the kernel the simulator, the planners and the
/// safety layer all use; FCL (fcl_backend.h) and CGAL (exact_reference.h) check it.
///
/// With axial offset a = (p - c)·u and radial offset rho = |(p - c) - a u|:
///   outside: d = sqrt(max(0, |a| - l/2)^2 + max(0, rho - r)^2)   (the paper's d_min)
///   inside:  d = -min(l/2 - |a|, r - rho)                          (signed, negative)

#include "geometry/shapes.h"

namespace vp::geometry {

/// Axial and radial offsets of a point from a cylinder's centre.
struct CylinderCoordinates {
  double axial = 0.0;                ///< a = (p - c)·u, m
  double radial = 0.0;               ///< rho >= 0, m
  Vec3 radial_direction = Vec3::Zero();  ///< unit, perpendicular to the axis (any if rho == 0)
};
CylinderCoordinates ToCylinderCoordinates(const Vec3& p, const Cylinder& cylinder);

/// Signed distance from a point to the cylinder surface: > 0 outside, < 0 inside, m.
/// The hot-path query: no nearest point, no branches beyond max/min.
double PointCylinderSignedDistance(const Vec3& p, const Cylinder& cylinder);

/// The paper's d_min: Euclidean distance from a point to the solid cylinder (0 inside), m.
double PointCylinderGap(const Vec3& p, const Cylinder& cylinder);

/// Which part of the cylinder's boundary is nearest to a point.
enum class CylinderFeature { kSide, kCap, kRim };

/// Point-cylinder distance with the nearest surface point.
struct PointCylinderResult {
  double signed_distance = 0.0;      ///< m, negative inside
  Vec3 nearest_point = Vec3::Zero();  ///< on the cylinder surface, world frame
  CylinderFeature feature = CylinderFeature::kSide;
};
PointCylinderResult PointCylinderDistance(const Vec3& p, const Cylinder& cylinder);

/// What a sphere query should compute beyond the distance.
struct DistanceRequest {
  bool enable_nearest_points = true;
};

/// Sphere against one shape (or, for structure queries, against the nearest component).
struct DistanceResult {
  /// Signed surface-to-surface distance, m: > 0 separated, <= 0 touching or overlapping.
  double distance = 0.0;
  /// Penetration depth, m: max(0, -distance).
  double penetration() const { return distance < 0.0 ? -distance : 0.0; }
  /// Distance from the sphere centre to the solid shape (0 when the centre is inside), m.
  /// Collision in the paper's sense is `center_gap <= sphere radius + delta`.
  double center_gap = 0.0;
  Vec3 nearest_on_sphere = Vec3::Zero();  ///< world frame (if requested)
  Vec3 nearest_on_shape = Vec3::Zero();   ///< world frame, on the shape's surface (if requested)
  int component = -1;                     ///< index into the structure, -1 for single shapes
};

DistanceResult SphereCylinderDistance(const Sphere& sphere, const Cylinder& cylinder,
                                      const DistanceRequest& request = {});
DistanceResult SphereSphereDistance(const Sphere& a, const Sphere& b,
                                    const DistanceRequest& request = {});

/// A unit vector perpendicular to `u` (u unit); deterministic.
Vec3 AnyPerpendicular(const Vec3& u);

}  // namespace vp::geometry
