// Statistical test in the style of OMPL's tests/control/2dmap: the hardest landing query on the
// static vertiport (far corner of region A to a lower pad, sideways under the upper layer) is
// solved in at least 97 of 100 seeds, and every solution, flown in the simulator, succeeds
// without a collision and visits exactly the planned states. Iteration caps bind before the
// (generous) time budget, so the test's outcome does not depend on the machine.

#include "core/simulator.h"
#include "planners/ompl_planner.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace vp::planners {
namespace {

using core::Vec3;

struct Tally {
  int solved = 0;
  int flown_ok = 0;
};

Tally LandOneHundredTimes(const std::string& planner_name) {
  const core::Model model = core::testing::EditedModel([](core::ScenarioConfig* c) {
    c->num_uavs = 1;
    c->num_nces = 0;
  });
  OmplConfig config;
  config.planner = planner_name;
  KinodynamicPlanner planner(model, config);

  const auto& pads = model.structure().pads();
  const int pad = 0;  // pad_lower_px, under pad_upper_px
  EXPECT_LT(pads[pad].landing_point.z(), 1.0) << "expected a lower pad";
  PlanRequest r;
  r.p = Vec3(-1.5, 1.5, 4.5);
  r.mission.type = core::MissionType::kLanding;
  r.mission.start = r.p;
  r.mission.pad = pad;
  r.mission.destination = pads[pad].landing_point;
  r.max_steps = 400;
  r.time_budget_s = 600.0;  // not binding, also under sanitizers: the iteration cap is
  r.max_iterations = 30000;

  Tally tally;
  core::StepResult result;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    r.seed = seed;
    const PlanResult plan = planner.Plan(r);
    if (!plan.solved()) continue;
    ++tally.solved;
    core::EpisodeState s = core::testing::QuietState(model);
    s.uavs[0].p = r.p;
    s.uavs[0].v = Vec3::Zero();
    s.uavs[0].mission = r.mission;
    bool exact = true;
    for (std::size_t k = 0; k < plan.trajectory.a.size() && !s.done; ++k) {
      core::Step(model, {plan.trajectory.a[k]}, &s, &result);
      exact &= s.uavs[0].p == plan.trajectory.p[k + 1] && s.uavs[0].v == plan.trajectory.v[k + 1];
    }
    const bool ok = exact && s.uavs[0].status == core::UavStatus::kSuccess &&
                    s.uavs[0].collision == core::CollisionKind::kNone && s.uavs[0].boundary_exits == 0;
    EXPECT_TRUE(ok) << planner_name << " seed " << seed << ": exact " << exact << ", status "
                    << core::ToString(s.uavs[0].status) << ", min clearance " << s.uavs[0].min_clearance;
    tally.flown_ok += ok;
  }
  std::printf("%s: solved %d / 100 seeds, %d flown collision-free to success\n", planner_name.c_str(),
              tally.solved, tally.flown_ok);
  return tally;
}

TEST(OmplLandingTest, SstLandsUnderTheUpperLayerIn97Of100Seeds) {
  const Tally t = LandOneHundredTimes("SST");
  EXPECT_GE(t.solved, 97);
  EXPECT_EQ(t.flown_ok, t.solved);
}

TEST(OmplLandingTest, RrtLandsUnderTheUpperLayerIn97Of100Seeds) {
  const Tally t = LandOneHundredTimes("RRT");
  EXPECT_GE(t.solved, 97);
  EXPECT_EQ(t.flown_ok, t.solved);
}

}  // namespace
}  // namespace vp::planners
