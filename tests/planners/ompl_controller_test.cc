// The OMPL controller and its bad-input handling: unknown planners and impossible budgets are
// clear errors, unreachable goals are counted failures that never hang, the same seed plans
// the same trajectory, and a short run on the paper scenario flies without exceptions.

#include "base/config_reader.h"
#include "core/metrics.h"
#include "core/runner.h"
#include "planners/controller_factory.h"
#include "planners/ompl_controller.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace vp::planners {
namespace {

using core::Vec3;

std::string ConfigErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OmplControllerTest, UnknownPlannerIsAClearErrorListingTheValidOnes) {
  const core::Model model = core::testing::PaperModel();
  const std::string msg = ConfigErrorOf([&] { MakeClassicalController("ompl:FMT", model); });
  EXPECT_NE(msg.find("'FMT'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("RRT, SST, KPIECE1, EST, PDST"), std::string::npos) << msg;
  EXPECT_NE(ConfigErrorOf([&] { MakeClassicalController("ompl:", model); }), "");
  EXPECT_NE(ConfigErrorOf([&] { MakeClassicalController("ompl:SST,bogus_key=1", model); }).find("bogus_key"),
            std::string::npos);
}

TEST(OmplControllerTest, NonPositiveBudgetsAreRejectedWithTheFieldAndValue) {
  const core::Model model = core::testing::PaperModel();
  const std::string zero = ConfigErrorOf([&] { MakeClassicalController("ompl:SST,time_budget_s=0", model); });
  EXPECT_NE(zero.find("time_budget_s"), std::string::npos) << zero;
  EXPECT_NE(zero.find("value 0"), std::string::npos) << zero;
  const std::string neg =
      ConfigErrorOf([&] { MakeClassicalController("ompl:RRT,initial_time_budget_s=-1", model); });
  EXPECT_NE(neg.find("initial_time_budget_s: value -1"), std::string::npos) << neg;
  EXPECT_NE(ConfigErrorOf([&] { MakeClassicalController("ompl:SST,max_iterations=-5", model); }), "");

  // Straight to the planner: a counted failure with a message, not a hang or a throw.
  KinodynamicPlanner planner(model, OmplConfig{});
  PlanRequest r;
  r.p = Vec3(0.0, 3.0, 3.0);
  r.mission.start = r.p;
  r.mission.destination = Vec3(1.0, 3.0, 3.0);
  r.time_budget_s = -1.0;
  const PlanResult result = planner.Plan(r);
  EXPECT_EQ(result.status, PlanStatus::kError);
  EXPECT_NE(result.message.find("must be > 0"), std::string::npos) << result.message;
}

TEST(OmplControllerTest, UnreachableGoalsFailAtTheIterationCap) {
  const core::Model model = core::testing::PaperModel();
  KinodynamicPlanner planner(model, OmplConfig{});
  PlanRequest r;
  r.p = Vec3(-3.0, 3.0, 3.0);
  r.mission.start = r.p;
  r.max_iterations = 2000;
  r.time_budget_s = 600.0;  // not binding: the cap is, so the outcome does not depend on the machine

  // Inside the spine: rejected up front, naming the component.
  r.mission.destination = Vec3(0.0, 0.0, 0.8);
  PlanResult result = planner.Plan(r);
  EXPECT_EQ(result.status, PlanStatus::kInvalidGoal);
  EXPECT_NE(result.message.find("spine"), std::string::npos) << result.message;

  // A free destination walled in by a static sphere (a parked NCE) that covers it: no
  // solution, and the planner stops at its iteration cap.
  r.mission.destination = Vec3(3.0, 3.0, 3.0);
  MovingSphere wall;
  wall.p0 = Vec3(3.0, 3.0, 3.3);
  wall.threshold = 0.5;
  wall.origin_step = 0;
  r.obstacles.spheres.push_back(wall);
  result = planner.Plan(r);
  EXPECT_FALSE(result.solved());
  EXPECT_TRUE(result.status == PlanStatus::kApproximate || result.status == PlanStatus::kNoSolution)
      << ToString(result.status);
  EXPECT_EQ(result.iterations, r.max_iterations + 1);  // the check that ended the loop counts

  // A start already in collision.
  r.obstacles.spheres.clear();
  r.p = Vec3(0.0, 0.0, 1.0);
  EXPECT_EQ(planner.Plan(r).status, PlanStatus::kInvalidStart);
}

TEST(OmplControllerTest, SameSeedAndIterationCapPlanTheSameTrajectory) {
  const core::Model model = core::testing::PaperModel();
  OmplConfig config;
  config.max_iterations = 20000;
  KinodynamicPlanner a(model, config), b(model, config);
  PlanRequest r;
  r.p = Vec3(1.5, -1.5, 4.5);
  r.mission.type = core::MissionType::kLanding;
  r.mission.start = r.p;
  r.mission.pad = 3;
  r.mission.destination = model.structure().pads()[3].landing_point;
  r.time_budget_s = 5.0;  // not binding: the iteration cap is
  r.seed = 77;
  const PlanResult first = a.Plan(r);
  const PlanResult again = b.Plan(r);
  ASSERT_TRUE(first.solved()) << first.message;
  ASSERT_TRUE(again.solved()) << again.message;
  EXPECT_EQ(first.iterations, again.iterations);
  EXPECT_EQ(first.trajectory.p, again.trajectory.p);
  EXPECT_EQ(first.trajectory.a, again.trajectory.a);
  r.seed = 78;
  EXPECT_NE(a.Plan(r).trajectory.p, first.trajectory.p);
}

TEST(OmplControllerTest, IterationCappedRunsRepeatExactly) {
  // Budgets far above what the cap needs: the cap decides, so the runs are identical.
  const core::Model model = core::testing::PaperModel();
  const std::string name = "ompl:SST,max_iterations=3000,time_budget_s=10,initial_time_budget_s=10";
  core::RunOptions options;
  options.episodes = 2;
  options.seed = 3;
  std::vector<std::vector<core::MissionRecord>> runs;
  for (int k = 0; k < 2; ++k) {
    auto controller = MakeClassicalController(name, model);
    runs.push_back(core::RunEpisodes(model, controller.get(), options).missions);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    EXPECT_EQ(runs[0][i].outcome, runs[1][i].outcome) << i;
    EXPECT_EQ(runs[0][i].arrival_time_s, runs[1][i].arrival_time_s) << i;
    EXPECT_EQ(runs[0][i].min_clearance_m, runs[1][i].min_clearance_m) << i;
  }
}

TEST(OmplControllerTest, IterationCappedSstFliesThreePaperEpisodesWithoutStructureHits) {
  // Iteration-capped (budgets not binding), so the outcome does not depend on the machine.
  const core::Model model = core::testing::PaperModel();
  const std::string name = "ompl:SST,max_iterations=3000,time_budget_s=600,initial_time_budget_s=600";
  std::unique_ptr<core::Controller> controller = MakeClassicalController(name, model);
  ASSERT_NE(controller, nullptr);
  EXPECT_EQ(controller->name(), name);
  core::RunOptions options;
  options.episodes = 3;
  options.seed = 1;
  const core::RunResult run = core::RunEpisodes(model, controller.get(), options);
  const core::RunSummary s = core::Summarise(run);
  EXPECT_EQ(s.uav_missions, 18);
  EXPECT_EQ(s.uav_structure, 0);
  EXPECT_GE(s.successes, 16);
  EXPECT_EQ(run.non_finite_actions, 0);
  nlohmann::json stats;
  controller->WriteStats(&stats);
  EXPECT_EQ(stats["planner"], "SST");
  EXPECT_EQ(stats["initial_plans"]["count"], 18);
  for (const char* key : {"replan_time_s", "replans_per_episode", "fallbacks", "failures"}) {
    EXPECT_TRUE(stats.contains(key)) << key;
  }
  EXPECT_EQ(stats["replans_per_episode"]["count"], 3);
}

}  // namespace
}  // namespace vp::planners
