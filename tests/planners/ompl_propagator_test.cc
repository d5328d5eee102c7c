// The OMPL state propagator is the simulator's own step: propagating through OMPL and stepping
// core::Step give the same states, bit for bit, including at the acceleration and speed limits.

#include "base/rng.h"
#include "core/simulator.h"
#include "planners/ompl_planner.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>

namespace vp::planners {
namespace {

using core::Vec3;

core::Model OneUavModel() {
  return core::testing::EditedModel([](core::ScenarioConfig* c) {
    c->num_uavs = 1;
    c->num_nces = 0;
  });
}

TEST(OmplPropagatorTest, EqualsTheSimulatorStepBitForBit) {
  const core::Model model = OneUavModel();
  KinodynamicPlanner planner(model, OmplConfig{});
  core::Rng rng(11);
  core::StepResult result;
  int limited_steps = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Commands up to 2 a_max (clipped by both) and speeds near v_max (speed clipping).
    const Vec3 p(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(2, 4));
    Vec3 v(rng.Normal(), rng.Normal(), rng.Normal());
    v *= rng.Uniform(0.0, 1.0) * model.config().v_max / std::max(v.norm(), 1e-9);
    const Vec3 a(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
    const int steps = 1 + static_cast<int>(rng.Below(10));

    const auto ompl_states = planner.PropagateWithOmpl(p, v, a, steps);
    ASSERT_EQ(static_cast<int>(ompl_states.size()), steps);

    core::EpisodeState s = core::testing::QuietState(model);
    s.uavs[0].p = p;
    s.uavs[0].v = v;
    for (int k = 0; k < steps; ++k) {
      core::Step(model, {a}, &s, &result);
      limited_steps += result.limit_exceeded[0];
      // Exact equality: the same function on the same doubles (the issue asks <= 1e-12).
      EXPECT_EQ(ompl_states[k].first, s.uavs[0].p) << "trial " << trial << " step " << k;
      EXPECT_EQ(ompl_states[k].second, s.uavs[0].v) << "trial " << trial << " step " << k;
      EXPECT_LE((ompl_states[k].first - s.uavs[0].p).norm(), 1e-12);
      if (!s.uavs[0].active()) break;  // a sampled start may leave the airspace: stop there
    }
  }
  // The trials must exercise the limit branches of the integrator.
  EXPECT_GT(limited_steps, 100);
}

TEST(OmplPropagatorTest, PlannedTrajectoryIsFlownExactlyBySimulator) {
  const core::Model model = OneUavModel();
  OmplConfig config;
  config.planner = "RRT";
  KinodynamicPlanner planner(model, config);
  core::EpisodeState s = core::testing::QuietState(model);
  PlanRequest r;
  r.p = Vec3(-1.5, 1.5, 4.5);
  r.mission.type = core::MissionType::kLanding;
  r.mission.pad = 0;
  r.mission.destination = model.structure().pads()[0].landing_point;
  r.seed = 3;
  r.max_iterations = 30000;  // the cap, not the wall clock, limits the search
  r.time_budget_s = 600.0;
  const PlanResult plan = planner.Plan(r);
  ASSERT_TRUE(plan.solved()) << plan.message;
  s.uavs[0].p = r.p;
  s.uavs[0].v = r.v;
  s.uavs[0].mission = r.mission;
  core::StepResult result;
  for (std::size_t k = 0; k < plan.trajectory.a.size() && !s.done; ++k) {
    core::Step(model, {plan.trajectory.a[k]}, &s, &result);
    ASSERT_EQ(s.uavs[0].p, plan.trajectory.p[k + 1]) << "step " << k;
    ASSERT_EQ(s.uavs[0].v, plan.trajectory.v[k + 1]) << "step " << k;
  }
  EXPECT_EQ(s.uavs[0].status, core::UavStatus::kSuccess);
}

}  // namespace
}  // namespace vp::planners
