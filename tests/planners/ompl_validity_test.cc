// The planners' state validity: OMPL's checker says exactly what the closed form says about the
// structure (the occupancy tree only pre-checks), with the simulator's threshold plus the
// margin; dynamic obstacles are checked at the state's own time.

#include "base/rng.h"
#include "planners/ompl_planner.h"
#include "tests/core/test_world.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace vp::planners {
namespace {

using core::Vec3;

// A point near the structure: on some component's surface, pushed out or in by up to 0.4 m.
Vec3 NearStructurePoint(const core::Model& model, core::Rng* rng) {
  const auto& comps = model.structure().components();
  const geometry::Cylinder& c = comps[rng->Below(static_cast<std::uint32_t>(comps.size()))].shape.cylinder;
  const Vec3 u = c.axis.normalized();
  const Vec3 w = geometry::AnyPerpendicular(u);
  const Vec3 w2 = u.cross(w);
  const double angle = rng->Uniform(0.0, 6.283185307179586);
  const Vec3 radial = std::cos(angle) * w + std::sin(angle) * w2;
  const double axial = rng->Uniform(-0.7, 0.7) * c.length;
  const double rho = rng->Uniform(0.0, c.radius + 0.4);
  return c.center + axial * u + rho * radial;
}

TEST(OmplValidityTest, StructureVerdictIsTheClosedFormWithMargin) {
  const core::Model model = core::testing::PaperModel();
  OmplConfig config;
  KinodynamicPlanner planner(model, config);
  // The same pre-check tree the planner builds.
  const geometry::StructureOccupancy occupancy(
      model.structure(), CheckerOccupancyOptions(model, MarginsOf(model, config)));
  const double threshold = model.structure_threshold() + config.safety_margin;
  PlanRequest clear_start;  // no dynamic obstacles, starting well clear of everything
  clear_start.p = Vec3(3.0, 3.0, 3.0);
  PlanRequest tight_start = clear_start;  // starting inside the margin above the spine
  tight_start.p = Vec3(0.0, 0.0, 1.6 + model.structure_threshold() + 0.5 * config.safety_margin);
  const int full = 100;  // well past any margin ramp
  core::Rng rng(5);
  int occupied_but_valid = 0, invalid = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p = NearStructurePoint(model, &rng);
    const double sd = model.structure().PointDistance(p).signed_distance;
    const bool in_air = planner.checker().InAirspace(p);
    const bool expected = in_air && sd > threshold;
    const bool ompl = planner.OmplStateValid(clear_start, p, Vec3::Zero(), full);
    ASSERT_EQ(ompl, expected) << "p = (" << p.transpose() << "), signed distance " << sd;
    // Never valid within r + delta + margin of the structure.
    if (sd <= threshold) {
      EXPECT_FALSE(ompl);
      ++invalid;
    }
    // From a clear start the full margin holds from the first state on; from a start inside the
    // margin it grows from zero (only the simulator's rule) so the UAV can get out.
    EXPECT_EQ(planner.OmplStateValid(clear_start, p, Vec3::Zero(), 0), expected);
    EXPECT_EQ(planner.OmplStateValid(tight_start, p, Vec3::Zero(), 0), in_air && sd > model.structure_threshold());
    EXPECT_EQ(planner.OmplStateValid(tight_start, p, Vec3::Zero(), full), expected);
    occupied_but_valid += expected && occupancy.IsOccupied(p);
  }
  EXPECT_GT(invalid, 300);
  // The occupancy tree is conservative: some states it flags near the structure are valid, and
  // the verdict for them came from the closed form.
  EXPECT_GT(occupied_but_valid, 10);
}

TEST(OmplValidityTest, OtherUavPlanIsAnObstacleOnlyAtItsTime) {
  const core::Model model = core::testing::PaperModel();
  KinodynamicPlanner planner(model, OmplConfig{});
  Trajectory other;
  other.start_step = 10;
  for (int k = 0; k <= 20; ++k) {
    other.p.push_back(Vec3(-3.0 + 0.1 * k, 3.0, 3.0));
    other.v.push_back(Vec3(1.0, 0.0, 0.0));
    if (k < 20) other.a.push_back(Vec3::Zero());
  }
  PlanRequest r;
  r.p = Vec3(3.0, -3.0, 3.0);  // clear of everything: full margins throughout
  r.start_step = 10;
  r.obstacles.uav_plans.push_back(&other);
  const Vec3 at_step_15 = other.p[5];
  // Plan step k is absolute step 10 + k.
  EXPECT_FALSE(planner.OmplStateValid(r, at_step_15, Vec3::Zero(), 5));
  EXPECT_TRUE(planner.OmplStateValid(r, at_step_15, Vec3::Zero(), 15));
  // Past its end the other UAV holds its last position unless it reached its goal.
  const Vec3 last = other.p.back();
  EXPECT_FALSE(planner.OmplStateValid(r, last, Vec3::Zero(), 40));
  other.reaches_goal = true;
  EXPECT_TRUE(planner.OmplStateValid(r, last, Vec3::Zero(), 40));
  // Separation: the simulator's 2 r + delta plus the margin.
  const double sep = model.uav_uav_threshold() + OmplConfig{}.uav_margin;
  other.reaches_goal = false;
  EXPECT_FALSE(planner.OmplStateValid(r, last + Vec3(sep - 1e-9, 0, 0), Vec3::Zero(), 40));
  EXPECT_TRUE(planner.OmplStateValid(r, last + Vec3(sep + 1e-9, 0, 0), Vec3::Zero(), 40));
}

TEST(OmplValidityTest, NcePredictionMovesAndInflatesWithTime) {
  const core::Model model = core::testing::PaperModel();
  OmplConfig config;
  KinodynamicPlanner planner(model, config);
  MovingSphere nce;
  nce.p0 = Vec3(0.0, -3.0, 3.0);
  nce.v0 = Vec3(0.1, 0.0, 0.0);
  nce.threshold = model.uav_nce_threshold();
  nce.margin = config.nce_margin;
  nce.inflation_rate = 0.05;
  nce.inflation_max = 0.5;
  PlanRequest r;
  r.p = Vec3(3.0, 3.0, 3.0);
  r.obstacles.spheres.push_back(nce);
  const double dt = model.config().dt;
  // After 10 s the prediction is 1 m further along x and 0.5 m wider.
  const int k = static_cast<int>(std::lround(10.0 / dt));
  const Vec3 centre = nce.p0 + Vec3(1.0, 0.0, 0.0);
  const double radius = nce.threshold + nce.margin + 0.5;
  EXPECT_FALSE(planner.OmplStateValid(r, centre + Vec3(0, 0, radius - 1e-6), Vec3::Zero(), k));
  EXPECT_TRUE(planner.OmplStateValid(r, centre + Vec3(0, 0, radius + 1e-6), Vec3::Zero(), k));
  // At the start the NCE is where it was seen.
  EXPECT_TRUE(planner.OmplStateValid(r, centre, Vec3::Zero(), 0));
  EXPECT_FALSE(planner.OmplStateValid(r, nce.p0, Vec3::Zero(), 0));
}

TEST(OmplValidityTest, ClearanceIsTheSurfaceGap) {
  const core::Model model = core::testing::PaperModel();
  KinodynamicPlanner planner(model, OmplConfig{});
  const Vec3 p(0.0, 0.0, 2.5);  // above the spine top (z = 1.6)
  EXPECT_NEAR(planner.checker().Clearance(p, 0, {}), 2.5 - 1.6 - model.config().uav_radius, 1e-12);
}

}  // namespace
}  // namespace vp::planners
