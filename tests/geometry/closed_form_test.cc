// The closed-form sphere/capped-cylinder distances: hand-computed cases (every region, on the
// axis, oblique axes), then against brute-force dense sampling of the cylinder surface.

#include "geometry/closed_form.h"

#include "base/rng.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace vp::geometry {
namespace {

constexpr double kTol = 1e-12;

void ExpectNear(const Vec3& actual, const Vec3& expected, double tol = kTol) {
  EXPECT_LE((actual - expected).norm(), tol) << "actual   " << actual.transpose()
                                             << "\nexpected " << expected.transpose();
}

/// centre (1, 2, 3), axis z, radius 0.5, length 2 (caps at z = 2 and z = 4).
Cylinder Upright() {
  Cylinder c;
  c.center = Vec3(1, 2, 3);
  c.axis = Vec3::UnitZ();
  c.radius = 0.5;
  c.length = 2.0;
  return c;
}

struct HandCase {
  const char* name;
  Vec3 p;
  double signed_distance;
  Vec3 nearest;
  CylinderFeature feature;
};

TEST(ClosedFormTest, HandComputedCasesUprightCylinder) {
  const Cylinder c = Upright();
  const HandCase cases[] = {
      {"side", {2.5, 2, 3.25}, 1.0, {1.5, 2, 3.25}, CylinderFeature::kSide},
      {"side, -y", {1, 0.5, 2.5}, 1.0, {1, 1.5, 2.5}, CylinderFeature::kSide},
      {"top cap", {1.2, 2, 4.75}, 0.75, {1.2, 2, 4}, CylinderFeature::kCap},
      {"bottom cap", {0.9, 2.1, 1.5}, 0.5, {0.9, 2.1, 2}, CylinderFeature::kCap},
      {"top rim, 3-4-5", {1.8, 2, 4.4}, 0.5, {1.5, 2, 4}, CylinderFeature::kRim},
      {"bottom rim", {1, 2.9, 1.7}, 0.5, {1, 2.5, 2}, CylinderFeature::kRim},
      {"inside, nearer the side", {1.4, 2, 3.1}, -0.1, {1.5, 2, 3.1}, CylinderFeature::kSide},
      {"inside, nearer the top", {1, 2.1, 3.95}, -0.05, {1, 2.1, 4}, CylinderFeature::kCap},
      {"on the axis, inside", {1, 2, 3.8}, -0.2, {1, 2, 4}, CylinderFeature::kCap},
      {"on the axis, above", {1, 2, 5}, 1.0, {1, 2, 4}, CylinderFeature::kCap},
      {"on the side surface", {1.5, 2, 3.5}, 0.0, {1.5, 2, 3.5}, CylinderFeature::kSide},
  };
  for (const HandCase& hc : cases) {
    SCOPED_TRACE(hc.name);
    const PointCylinderResult r = PointCylinderDistance(hc.p, c);
    EXPECT_NEAR(r.signed_distance, hc.signed_distance, kTol);
    EXPECT_NEAR(PointCylinderSignedDistance(hc.p, c), hc.signed_distance, kTol);
    EXPECT_NEAR(PointCylinderGap(hc.p, c), std::max(0.0, hc.signed_distance), kTol);
    ExpectNear(r.nearest_point, hc.nearest);
    EXPECT_EQ(r.feature, hc.feature);
  }
}

TEST(ClosedFormTest, CentreOfTheCylinderIsNearestToTheSide) {
  // On the axis at the centre: the side (0.5 away) is nearer than the caps (1 away); any
  // radial direction is correct, but it must be perpendicular to the axis.
  const Cylinder c = Upright();
  const PointCylinderResult r = PointCylinderDistance(c.center, c);
  EXPECT_DOUBLE_EQ(r.signed_distance, -0.5);
  EXPECT_EQ(r.feature, CylinderFeature::kSide);
  EXPECT_NEAR((r.nearest_point - c.center).norm(), 0.5, kTol);
  EXPECT_NEAR((r.nearest_point - c.center).dot(c.axis), 0.0, kTol);
}

TEST(ClosedFormTest, HandComputedCasesObliqueAxis) {
  // Axis (0, 0.6, 0.8); (1, 0, 0) is perpendicular to it. Radius 1, length 4.
  Cylinder c;
  c.axis = Vec3(0, 0.6, 0.8);
  c.radius = 1.0;
  c.length = 4.0;
  const Vec3 u = c.axis, v = Vec3::UnitX();
  const HandCase cases[] = {
      {"side", 3 * v + 1 * u, 2.0, v + u, CylinderFeature::kSide},
      {"cap", 0.5 * v + 2.75 * u, 0.75, 0.5 * v + 2 * u, CylinderFeature::kCap},
      {"rim", 1.3 * v - 2.4 * u, 0.5, v - 2 * u, CylinderFeature::kRim},
      {"inside", 0.25 * v + 1.5 * u, -0.5, 0.25 * v + 2 * u, CylinderFeature::kCap},
  };
  for (const HandCase& hc : cases) {
    SCOPED_TRACE(hc.name);
    const PointCylinderResult r = PointCylinderDistance(hc.p, c);
    EXPECT_NEAR(r.signed_distance, hc.signed_distance, kTol);
    EXPECT_NEAR(PointCylinderSignedDistance(hc.p, c), hc.signed_distance, kTol);
    ExpectNear(r.nearest_point, hc.nearest);
    EXPECT_EQ(r.feature, hc.feature);
  }
  const CylinderCoordinates cc = ToCylinderCoordinates(3 * v + 1 * u, c);
  EXPECT_NEAR(cc.axial, 1.0, kTol);
  EXPECT_NEAR(cc.radial, 3.0, kTol);
  ExpectNear(cc.radial_direction, v);
}

TEST(ClosedFormTest, SphereCylinderDistanceAndNearestPoints) {
  const Cylinder c = Upright();
  // Separated: centre 1 m from the side, radius 0.25.
  DistanceResult r = SphereCylinderDistance({{2.5, 2, 3.25}, 0.25}, c);
  EXPECT_NEAR(r.distance, 0.75, kTol);
  EXPECT_NEAR(r.penetration(), 0.0, kTol);
  EXPECT_NEAR(r.center_gap, 1.0, kTol);
  ExpectNear(r.nearest_on_shape, {1.5, 2, 3.25});
  ExpectNear(r.nearest_on_sphere, {2.25, 2, 3.25});

  // Centre outside, sphere overlapping the top cap by 0.15.
  r = SphereCylinderDistance({{1.2, 2, 4.1}, 0.25}, c);
  EXPECT_NEAR(r.distance, -0.15, kTol);
  EXPECT_NEAR(r.penetration(), 0.15, kTol);
  EXPECT_NEAR(r.center_gap, 0.1, kTol);
  ExpectNear(r.nearest_on_shape, {1.2, 2, 4});
  ExpectNear(r.nearest_on_sphere, {1.2, 2, 3.85});  // deepest point, inside the cylinder

  // Centre inside, 0.1 below the side: the sphere's far side is the reported point.
  r = SphereCylinderDistance({{1.4, 2, 3.1}, 0.25}, c);
  EXPECT_NEAR(r.distance, -0.35, kTol);
  EXPECT_NEAR(r.penetration(), 0.35, kTol);
  EXPECT_EQ(r.center_gap, 0.0);
  ExpectNear(r.nearest_on_shape, {1.5, 2, 3.1});
  ExpectNear(r.nearest_on_sphere, {1.15, 2, 3.1});

  // Without nearest points the distances are the same.
  const DistanceResult lean = SphereCylinderDistance({{1.4, 2, 3.1}, 0.25}, c, {false});
  EXPECT_EQ(lean.distance, r.distance);
  EXPECT_EQ(lean.center_gap, r.center_gap);
}

TEST(ClosedFormTest, SphereSphereDistance) {
  const DistanceResult r = SphereSphereDistance({{0, 0, 0}, 1.0}, {{3, 4, 0}, 1.5});
  EXPECT_NEAR(r.distance, 2.5, kTol);
  EXPECT_NEAR(r.center_gap, 3.5, kTol);
  ExpectNear(r.nearest_on_sphere, {0.6, 0.8, 0});
  ExpectNear(r.nearest_on_shape, {2.1, 2.8, 0});
  const DistanceResult overlap = SphereSphereDistance({{0, 0, 0}, 1.0}, {{0, 0, 1.5}, 1.0});
  EXPECT_NEAR(overlap.distance, -0.5, kTol);
  EXPECT_NEAR(overlap.penetration(), 0.5, kTol);
}

TEST(ClosedFormTest, AnyPerpendicularIsUnitAndPerpendicular) {
  core::Rng rng(7);
  const Vec3 fixed[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ(),
                        Vec3(1, 1, 1).normalized()};
  for (const Vec3& u : fixed) {
    const Vec3 e = AnyPerpendicular(u);
    EXPECT_NEAR(e.norm(), 1.0, kTol);
    EXPECT_NEAR(e.dot(u), 0.0, kTol);
  }
  for (int i = 0; i < 1000; ++i) {
    Vec3 u;
    for (int k = 0; k < 3; ++k) u[k] = rng.Normal();
    u.normalize();
    const Vec3 e = AnyPerpendicular(u);
    EXPECT_NEAR(e.norm(), 1.0, kTol);
    EXPECT_NEAR(e.dot(u), 0.0, kTol);
  }
}

/// Minimum distance from p to a dense grid of points on the cylinder's surface, and the
/// grid's resolution: every surface point lies within `resolution` of a grid point.
double SampledSurfaceDistance(const Vec3& p, const Cylinder& c, double* resolution) {
  constexpr int kAngles = 720, kAxial = 400, kRadial = 200;
  const double h = c.half_length();
  const Vec3 e1 = AnyPerpendicular(c.axis);
  const Vec3 e2 = c.axis.cross(e1);
  const double dtheta = 2 * 3.14159265358979323846 / kAngles;
  const double da = 2 * h / kAxial, dr = c.radius / kRadial;
  // Half the grid diagonal on the side and on the caps (the chord at the rim is the widest).
  const double chord = 2 * c.radius * std::sin(dtheta / 4);
  *resolution = std::max(std::hypot(chord, da / 2), std::hypot(chord, dr / 2));
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kAngles; ++k) {
    const Vec3 dir = std::cos(k * dtheta) * e1 + std::sin(k * dtheta) * e2;
    for (int i = 0; i <= kAxial; ++i) {
      const Vec3 s = c.center + (-h + i * da) * c.axis + c.radius * dir;
      best = std::min(best, (p - s).squaredNorm());
    }
    for (int j = 0; j < kRadial; ++j) {
      for (double side : {-1.0, 1.0}) {
        const Vec3 s = c.center + side * h * c.axis + (j * dr) * dir;
        best = std::min(best, (p - s).squaredNorm());
      }
    }
  }
  return std::sqrt(best);
}

TEST(ClosedFormTest, MatchesDenseSurfaceSamplingAtObliqueAxes) {
  // The sampled minimum is a distance to actual surface points, so it can only be larger
  // than the true distance to the surface, and by at most the grid resolution.
  core::Rng rng(11);
  int inside = 0;
  for (int trial = 0; trial < 150; ++trial) {
    Cylinder c;
    for (int k = 0; k < 3; ++k) c.center[k] = rng.Uniform(-1, 1);
    for (int k = 0; k < 3; ++k) c.axis[k] = rng.Normal();
    c.axis.normalize();
    c.radius = rng.Uniform(0.05, 0.5);
    c.length = rng.Uniform(0.1, 2.0);
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = c.center[k] + rng.Uniform(-1.5, 1.5);
    const double sd = PointCylinderSignedDistance(p, c);
    inside += sd < 0;
    double resolution = 0.0;
    const double sampled = SampledSurfaceDistance(p, c, &resolution);
    SCOPED_TRACE(testing::Message() << "trial " << trial << " p " << p.transpose() << " c "
                                    << c.center.transpose() << " u " << c.axis.transpose()
                                    << " r " << c.radius << " l " << c.length);
    EXPECT_GE(sampled, std::abs(sd) - 1e-12);
    EXPECT_LE(sampled, std::abs(sd) + resolution);
    // The nearest point is on the surface, at the reported distance.
    const PointCylinderResult r = PointCylinderDistance(p, c);
    EXPECT_NEAR((r.nearest_point - p).norm(), std::abs(sd), 1e-12);
    EXPECT_NEAR(PointCylinderSignedDistance(r.nearest_point, c), 0.0, 1e-12);
  }
  EXPECT_GT(inside, 0) << "the random points should include some inside the cylinder";
}

}  // namespace
}  // namespace vp::geometry
