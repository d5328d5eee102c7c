// FCL 0.7 backend: single sphere-cylinder queries against the closed form, and the broadphase
// scene against brute-force loops over every pair.

#include "geometry/fcl_backend.h"

#include "base/rng.h"
#include "geometry/closed_form.h"
#include "geometry/vertiport_structure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace vp::geometry {
namespace {

// FCL's sphere-cylinder paths with GST_INDEP are closed form too; what is left is the rounding
// of its frame change (X_FC^-1 X_FS). Measured max ~1.3e-15 m over 10^6 validation samples;
// 1e-12 leaves room without hiding a wrong formula.
constexpr double kFclTolerance = 1e-12;

Cylinder Upright() {
  Cylinder c;
  c.center = Vec3(1, 2, 3);
  c.axis = Vec3::UnitZ();
  c.radius = 0.5;
  c.length = 2.0;
  return c;
}

void ExpectNear(const Vec3& actual, const Vec3& expected, double tol) {
  EXPECT_LE((actual - expected).norm(), tol) << "actual   " << actual.transpose()
                                             << "\nexpected " << expected.transpose();
}

TEST(FclBackendTest, HandComputedCases) {
  const Cylinder c = Upright();
  // Separated from the side.
  FclDistanceResult r = FclSphereCylinderDistance({{2.5, 2, 3.25}, 0.25}, c);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.result.distance, 0.75, kFclTolerance);
  EXPECT_NEAR(r.result.center_gap, 1.0, kFclTolerance);
  ExpectNear(r.result.nearest_on_shape, {1.5, 2, 3.25}, kFclTolerance);
  ExpectNear(r.result.nearest_on_sphere, {2.25, 2, 3.25}, kFclTolerance);
  // Centre outside, overlapping the top cap by 0.15: signed, not FCL's unsigned -1.
  r = FclSphereCylinderDistance({{1.2, 2, 4.1}, 0.25}, c);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.result.distance, -0.15, kFclTolerance);
  EXPECT_NEAR(r.result.penetration(), 0.15, kFclTolerance);
  ExpectNear(r.result.nearest_on_shape, {1.2, 2, 4}, kFclTolerance);
  ExpectNear(r.result.nearest_on_sphere, {1.2, 2, 3.85}, kFclTolerance);
  // Centre inside, 0.1 below the side.
  r = FclSphereCylinderDistance({{1.4, 2, 3.1}, 0.25}, c);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.result.distance, -0.35, kFclTolerance);
  EXPECT_EQ(r.result.center_gap, 0.0);
  ExpectNear(r.result.nearest_on_shape, {1.5, 2, 3.1}, kFclTolerance);
  ExpectNear(r.result.nearest_on_sphere, {1.15, 2, 3.1}, kFclTolerance);
  // Centre inside, nearer the bottom cap.
  r = FclSphereCylinderDistance({{1, 2.1, 2.05}, 0.1}, c, {false});
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.result.distance, -0.15, kFclTolerance);
  // Exactly touching the side.
  r = FclSphereCylinderDistance({{1.75, 2, 3}, 0.25}, c);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.result.distance, 0.0, kFclTolerance);
}

TEST(FclBackendTest, NonFiniteInputIsAFailureNotGarbage) {
  const Cylinder c = Upright();
  EXPECT_FALSE(FclSphereCylinderDistance({{NAN, 2, 3}, 0.25}, c).ok);
  EXPECT_FALSE(FclSphereCylinderDistance({{1, 2, 3}, NAN}, c).ok);
  Cylinder bad = c;
  bad.length = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(FclSphereCylinderDistance({{1, 2, 3}, 0.25}, bad).ok);
}

TEST(FclBackendTest, AgreesWithTheClosedFormOnRandomConfigurations) {
  core::Rng rng(17);
  int penetrating = 0, compared_points = 0;
  for (int i = 0; i < 20000; ++i) {
    Cylinder c;
    for (int k = 0; k < 3; ++k) c.center[k] = rng.Uniform(-2, 2);
    if (i % 2) {
      for (int k = 0; k < 3; ++k) c.axis[k] = rng.Normal();
      c.axis.normalize();
    } else {
      c.axis = Vec3::Zero();
      c.axis[rng.Below(3)] = 1.0;
    }
    c.radius = rng.Uniform(0.05, 0.5);
    c.length = rng.Uniform(0.1, 2.0);
    Sphere s;
    const double extent = c.half_length() + c.radius + 0.3;
    for (int k = 0; k < 3; ++k) s.center[k] = c.center[k] + rng.Uniform(-extent, extent);
    s.radius = i % 10 == 0 ? 0.0 : rng.Uniform(0.02, 0.3);
    SCOPED_TRACE(testing::Message() << "sphere " << s.center.transpose() << " r " << s.radius
                                    << " cylinder " << c.center.transpose() << " u "
                                    << c.axis.transpose() << " r " << c.radius << " l "
                                    << c.length);

    const DistanceResult cf = SphereCylinderDistance(s, c);
    const FclDistanceResult fcl = FclSphereCylinderDistance(s, c);
    ASSERT_TRUE(fcl.ok);
    ASSERT_NEAR(fcl.result.distance, cf.distance, kFclTolerance);
    EXPECT_NEAR(fcl.result.center_gap, cf.center_gap, kFclTolerance);
    penetrating += cf.distance < 0;
    // Collision verdicts agree away from the threshold.
    const double delta = 0.1;
    if (std::abs(cf.distance - delta) > 1e-9) {
      EXPECT_EQ(fcl.result.distance <= delta, cf.distance <= delta);
    }
    // Nearest points agree where they are unique: not on the axis, not on the inner boundary
    // between "nearer the cap" and "nearer the side", not at the centre-on-surface limit.
    const CylinderCoordinates cc = ToCylinderCoordinates(s.center, c);
    const double out_axial = std::abs(cc.axial) - c.half_length();
    const double out_radial = cc.radial - c.radius;
    const bool inside = out_axial < 0 && out_radial < 0;
    if (s.radius > 0 && cc.radial > 1e-6 && std::abs(cf.distance + s.radius) > 1e-6 &&
        !(inside && std::abs(out_axial - out_radial) < 1e-6)) {
      ExpectNear(fcl.result.nearest_on_shape, cf.nearest_on_shape, 1e-9);
      ExpectNear(fcl.result.nearest_on_sphere, cf.nearest_on_sphere, 1e-9);
      ++compared_points;
    }
  }
  EXPECT_GT(penetrating, 1000);
  EXPECT_GT(compared_points, 15000);
}

VertiportStructure LoadVertiport() { return VertiportStructure::Load("data/vertiport.yaml"); }

TEST(FclSceneTest, SphereToStructureFindsTheDeepestOfSeveralOverlaps) {
  // At (0.15, 0, 0.3) a 0.1 m sphere overlaps frame_lower_x (centre on its axis: -0.1 - 0.1),
  // frame_lower_y and the spine (0.05 - 0.1 each); the first overlapping component FCL's
  // tree visits need not be the deepest.
  const VertiportStructure vp = LoadVertiport();
  FclScene scene(vp, {0.1});
  scene.SetSpherePosition(0, {0.15, 0, 0.3});
  scene.Update();
  const FclDistanceResult r = scene.SphereToStructure(0);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(vp.components()[r.result.component].name, "frame_lower_x");
  EXPECT_NEAR(r.result.distance, -0.2, kFclTolerance);
  EXPECT_NEAR(PointCylinderSignedDistance(r.result.nearest_on_shape,
                                          vp.components()[r.result.component].shape.cylinder),
              0.0, 1e-9);
}

/// Contacts keyed by (sphere, other sphere or -1, component or -1).
using ContactKey = std::tuple<int, int, int>;

std::map<ContactKey, double> BruteForceContacts(const VertiportStructure& vp,
                                                const std::vector<Sphere>& spheres,
                                                double margin, double band,
                                                std::map<ContactKey, double>* borderline) {
  std::map<ContactKey, double> out;
  auto add = [&](ContactKey key, double d) {
    if (std::abs(d - margin) <= band) {
      (*borderline)[key] = d;
    } else if (d <= margin) {
      out[key] = d;
    }
  };
  for (int i = 0; i < static_cast<int>(spheres.size()); ++i) {
    for (int k = 0; k < static_cast<int>(vp.components().size()); ++k) {
      add({i, -1, k}, SphereCylinderDistance(spheres[i], vp.components()[k].shape.cylinder, {false}).distance);
    }
    for (int j = i + 1; j < static_cast<int>(spheres.size()); ++j) {
      add({i, j, -1}, SphereSphereDistance(spheres[i], spheres[j], {false}).distance);
    }
  }
  return out;
}

TEST(FclSceneTest, MatchesBruteForceLoops) {
  const VertiportStructure vp = LoadVertiport();
  const std::vector<double> radii = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.25, 0.25, 0.25, 0.25};
  FclScene scene(vp, radii);
  ASSERT_EQ(scene.num_spheres(), 10);
  core::Rng rng(23);
  int penetrating = 0, contacts_seen = 0;
  for (int round = 0; round < 200; ++round) {
    std::vector<Sphere> spheres(radii.size());
    for (int i = 0; i < scene.num_spheres(); ++i) {
      // Mostly around the structure, sometimes far above it.
      const double top = round % 5 == 0 ? 4.5 : 1.8;
      spheres[i] = {{rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5), rng.Uniform(-0.2, top)},
                    radii[i]};
      scene.SetSpherePosition(i, spheres[i].center);
    }
    scene.Update();

    for (int i = 0; i < scene.num_spheres(); ++i) {
      const DistanceResult expected = vp.SphereDistance(spheres[i]);
      const FclDistanceResult got = scene.SphereToStructure(i, {false});
      ASSERT_TRUE(got.ok);
      ASSERT_NEAR(got.result.distance, expected.distance, kFclTolerance)
          << "round " << round << " sphere " << i << " at " << spheres[i].center.transpose();
      // The reported component is one at that distance (ties may pick either).
      EXPECT_NEAR(SphereCylinderDistance(spheres[i], vp.components()[got.result.component].shape.cylinder)
                      .distance,
                  expected.distance, kFclTolerance);
      penetrating += expected.distance < 0;
    }

    for (double margin : {-0.05, 0.0, 0.1, 0.5}) {
      std::map<ContactKey, double> borderline;
      const std::map<ContactKey, double> expected =
          BruteForceContacts(vp, spheres, margin, 1e-9, &borderline);
      std::map<ContactKey, double> got;
      for (const FclScene::Contact& c : scene.ContactsWithin(margin)) {
        EXPECT_LE(c.distance, margin);
        const ContactKey key{c.sphere, c.other, c.component};
        EXPECT_TRUE(c.other == -1 ? c.component >= 0 : c.component == -1 && c.sphere < c.other);
        if (!borderline.count(key)) got[key] = c.distance;
      }
      ASSERT_EQ(got.size(), expected.size()) << "round " << round << " margin " << margin;
      for (const auto& [key, d] : expected) {
        ASSERT_TRUE(got.count(key)) << "missing contact " << std::get<0>(key) << " "
                                    << std::get<1>(key) << " " << std::get<2>(key);
        EXPECT_NEAR(got[key], d, kFclTolerance);
      }
      contacts_seen += static_cast<int>(expected.size());
    }
  }
  EXPECT_GT(penetrating, 50) << "the random rounds should include overlaps with the structure";
  EXPECT_GT(contacts_seen, 500);
}

TEST(FclSceneTest, MovedSceneStillAnswersAndBadIdsThrow) {
  const VertiportStructure vp = LoadVertiport();
  FclScene a(vp, {0.1, 0.25});
  a.SetSpherePosition(0, {1.1, 0, 1.65});  // 0.15 above pad_upper_px's top cap
  a.SetSpherePosition(1, {1.1, 0, 1.95});
  a.Update();
  FclScene b(std::move(a));
  const FclDistanceResult r = b.SphereToStructure(0);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(vp.components()[r.result.component].name, "pad_upper_px");
  EXPECT_NEAR(r.result.distance, 0.05, kFclTolerance);
  const std::vector<FclScene::Contact> contacts = b.ContactsWithin(0.0);
  ASSERT_EQ(contacts.size(), 1u);  // the two spheres overlap: 0.3 apart, radii 0.35
  EXPECT_EQ(contacts[0].sphere, 0);
  EXPECT_EQ(contacts[0].other, 1);
  EXPECT_EQ(contacts[0].component, -1);
  EXPECT_NEAR(contacts[0].distance, -0.05, kFclTolerance);
  EXPECT_THROW(b.SetSpherePosition(2, {0, 0, 0}), std::out_of_range);
}

}  // namespace
}  // namespace vp::geometry
