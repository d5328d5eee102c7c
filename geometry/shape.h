#pragma once
/// The solid of one structure component and the one function family every consumer uses on it.
/// Adding a shape (a sphere, a box, a capsule for another vertiport design) means: a struct in
/// shapes.h, its distance functions in their own file (as closed_form.h and
/// distance_derivatives.h do for the cylinder), one case in each function below and its YAML
/// `shape:` keys in vertiport_structure.cc. Nothing outside geometry/ names a concrete shape:
/// the simulator, observations, planners and the safety layer call these.

#include "geometry/shapes.h"
#include "geometry/distance_derivatives.h"

#include <cstdint>
#include <string>

namespace vp::geometry {

/// Which primitive a Shape holds.
enum class ShapeKind : std::uint8_t { kCylinder };

/// "cylinder" (the YAML `shape:` value).
const char* ToString(ShapeKind kind);

/// A component's solid: the kind and the parameters of that kind.
struct Shape {
  ShapeKind kind = ShapeKind::kCylinder;
  Cylinder cylinder;  ///< kind == kCylinder

  static Shape Of(const Cylinder& c) { return Shape{ShapeKind::kCylinder, c}; }
};

/// Signed distance from a point to the solid's surface: > 0 outside, < 0 inside, m.
double SignedDistance(const Vec3& p, const Shape& shape);

/// Signed distance with the nearest surface point (world frame).
struct SurfacePoint {
  double signed_distance = 0.0;      ///< m, negative inside
  Vec3 nearest_point = Vec3::Zero();  ///< on the surface, m
};
SurfacePoint NearestSurfacePoint(const Vec3& p, const Shape& shape);

/// Signed distance with its exact gradient and Hessian with respect to the point.
DistanceDerivatives SignedDistanceDerivatives(const Vec3& p, const Shape& shape);

/// Upper bound on the curvature of the distance field (largest Hessian eigenvalue) at points
/// outside the solid at distance >= 0, 1/m: a cylinder's side curves with 1 / radius.
double MaxSurfaceCurvature(const Shape& shape);

/// Axis-aligned bounds, m.
void ShapeBounds(const Shape& shape, Vec3* lo, Vec3* hi);

/// The fixed-size description the learned policies observe (SPEC section 4): centre, radius,
/// unit axis (zero if none) and half length along it (zero if none).
struct ShapeFeatures {
  Vec3 center = Vec3::Zero();
  double radius = 0.0;
  Vec3 axis = Vec3::Zero();
  double half_length = 0.0;
};
ShapeFeatures FeaturesOf(const Shape& shape);

}  // namespace vp::geometry
