#include "geometry/shape.h"

#include "geometry/closed_form.h"
#include "geometry/vertiport_structure.h"

namespace vp::geometry {

const char* ToString(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kCylinder: return "cylinder";
  }
  return "?";
}

double SignedDistance(const Vec3& p, const Shape& shape) {
  switch (shape.kind) {
    case ShapeKind::kCylinder: return PointCylinderSignedDistance(p, shape.cylinder);
  }
  return 0.0;
}

SurfacePoint NearestSurfacePoint(const Vec3& p, const Shape& shape) {
  SurfacePoint out;
  switch (shape.kind) {
    case ShapeKind::kCylinder: {
      const PointCylinderResult r = PointCylinderDistance(p, shape.cylinder);
      out.signed_distance = r.signed_distance;
      out.nearest_point = r.nearest_point;
      break;
    }
  }
  return out;
}

DistanceDerivatives SignedDistanceDerivatives(const Vec3& p, const Shape& shape) {
  switch (shape.kind) {
    case ShapeKind::kCylinder: return CylinderDistanceDerivatives(p, shape.cylinder);
  }
  return {};
}

double MaxSurfaceCurvature(const Shape& shape) {
  switch (shape.kind) {
    case ShapeKind::kCylinder: return 1.0 / shape.cylinder.radius;
  }
  return 0.0;
}

void ShapeBounds(const Shape& shape, Vec3* lo, Vec3* hi) {
  switch (shape.kind) {
    case ShapeKind::kCylinder: CylinderBounds(shape.cylinder, lo, hi); return;
  }
}

ShapeFeatures FeaturesOf(const Shape& shape) {
  ShapeFeatures f;
  switch (shape.kind) {
    case ShapeKind::kCylinder:
      f.center = shape.cylinder.center;
      f.radius = shape.cylinder.radius;
      f.axis = shape.cylinder.axis;
      f.half_length = shape.cylinder.half_length();
      break;
  }
  return f;
}

}  // namespace vp::geometry
