// OMPL planner costs: one lower-pad landing query per planner (static structure), and one
// space-time validity check (occupancy pre-check + closed form + 5 UAV plans + 4 NCEs).
// Run: planner_bench (from the repository root).

#include "planners/ompl_planner.h"

#include <benchmark/benchmark.h>

namespace vp::planners {
namespace {

using core::Vec3;

const core::Model& PaperModel() {
  static const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  return model;
}

PlanRequest LandingQuery(const core::Model& model) {
  PlanRequest r;
  r.p = Vec3(-1.5, 1.5, 4.5);
  r.mission.type = core::MissionType::kLanding;
  r.mission.start = r.p;
  r.mission.pad = 0;  // lower pad under the upper layer
  r.mission.destination = model.structure().pads()[0].landing_point;
  r.time_budget_s = 1.0;
  return r;
}

void BM_PlanLowerPadLanding(benchmark::State& state, const char* name) {
  const core::Model& model = PaperModel();
  OmplConfig config;
  config.planner = name;
  KinodynamicPlanner planner(model, config);
  PlanRequest r = LandingQuery(model);
  std::int64_t solved = 0, runs = 0;
  for (auto _ : state) {
    r.seed = static_cast<std::uint64_t>(++runs);
    solved += planner.Plan(r).solved();
  }
  state.counters["solved"] = double(solved) / double(runs);
}
BENCHMARK_CAPTURE(BM_PlanLowerPadLanding, RRT, "RRT")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanLowerPadLanding, SST, "SST")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanLowerPadLanding, KPIECE1, "KPIECE1")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanLowerPadLanding, EST, "EST")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanLowerPadLanding, PDST, "PDST")->Unit(benchmark::kMillisecond);

void BM_SpaceTimeValidity(benchmark::State& state) {
  const core::Model& model = PaperModel();
  KinodynamicPlanner planner(model, OmplConfig{});
  std::vector<Trajectory> plans(5);
  DynamicObstacles obstacles;
  for (int j = 0; j < 5; ++j) {
    for (int k = 0; k <= 200; ++k) {
      plans[j].p.push_back(Vec3(-4.0 + 0.04 * k, -4.0 + 2.0 * j, 3.0));
      plans[j].v.push_back(Vec3(0.4, 0.0, 0.0));
      if (k < 200) plans[j].a.push_back(Vec3::Zero());
    }
    obstacles.uav_plans.push_back(&plans[j]);
  }
  for (int k = 0; k < 4; ++k) {
    MovingSphere s;
    s.p0 = Vec3(-3.0 + 2.0 * k, 3.0, 2.0);
    s.v0 = Vec3(0.0, -0.1, 0.0);
    s.threshold = model.uav_nce_threshold();
    s.margin = 0.1;
    s.inflation_rate = 0.02;
    s.inflation_max = 0.5;
    obstacles.spheres.push_back(s);
  }
  const SpaceTimeChecker& checker = planner.checker();
  int step = 0;
  std::int64_t valid = 0;
  for (auto _ : state) {
    const Vec3 p(-4.5 + 0.009 * (step % 1000), 0.3 * (step % 30) - 4.5, 0.05 * (step % 100));
    valid += checker.IsValid(p, step % 200, obstacles, 0);
    ++step;
  }
  benchmark::DoNotOptimize(valid);
}
BENCHMARK(BM_SpaceTimeValidity);

}  // namespace
}  // namespace vp::planners

BENCHMARK_MAIN();
