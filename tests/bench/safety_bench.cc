// Latency of the safety projection of one UAV step (paper scenario, 6 UAVs, 4 NCEs).
//   BM_ProjectSafe           a UAV step whose command is already safe (the common case)
//   BM_ProjectRecorded/C     every recorded UAV step whose command was unsafe, cycled, from
//                            episodes flown by controller C (0: straight, 1: potential)
//   BM_IpoptRecorded/C       the same states, Ipopt only (analytic projection off)
// Recorded states come from flying the controller with the layer itself, so they are the
// states the layer meets in `vertiport run`. Counters: share of steps per path, Ipopt
// iterations, and the p50/p99 of the layer's own per-step wall-clock latency.

#include "core/simulator.h"
#include "planners/reactive.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

namespace {

using vp::core::Vec3;

const vp::core::Model& PaperModel() {
  static const vp::core::Model model = vp::core::Model::Load("data/scenarios/paper.yaml");
  return model;
}

struct Recorded {
  vp::core::EpisodeState state;
  int uav = 0;
  Vec3 nominal = Vec3::Zero();
};

std::unique_ptr<vp::core::Controller> MakeInner(int which) {
  if (which == 0) return std::make_unique<vp::planners::StraightController>();
  return std::make_unique<vp::planners::PotentialController>();
}

// Flies `episodes` episodes of seed 1 through the layer and keeps every UAV step whose nominal
// command was unsafe (capped at `limit`).
std::vector<Recorded> RecordUnsafe(int which, int episodes, std::size_t limit) {
  const auto& model = PaperModel();
  std::unique_ptr<vp::core::Controller> inner = MakeInner(which);
  // The layer's own inner controller is not used: Project() is called directly. The braking
  // layer records the states where a layer has work to do in any mode.
  vp::safety::SafetyLayer layer(std::make_unique<vp::planners::StraightController>(),
                                *vp::safety::ParseSafetySpec("ipopt,braking_decel=0.5"));
  std::vector<Recorded> out;
  vp::core::EpisodeState s;
  vp::core::StepResult r;
  std::vector<Vec3> nominal(model.config().num_uavs), actions(model.config().num_uavs);
  for (int e = 0; e < episodes && out.size() < limit; ++e) {
    vp::core::ResetEpisode(model, 1, e, &s);
    inner->BeginEpisode(model, s);
    layer.BeginEpisode(model, s);
    while (!s.done) {
      inner->Act(model, s, nullptr, &nominal);
      for (int i = 0; i < model.config().num_uavs; ++i) {
        if (!s.uavs[i].active()) continue;
        const auto o = layer.Project(model, s, i, nominal[i]);
        actions[i] = o.action;
        if (o.path != vp::safety::ProjectionPath::kNominalSafe && out.size() < limit) {
          out.push_back({s, i, nominal[i]});
        }
      }
      vp::core::Step(model, actions, &s, &r);
    }
  }
  return out;
}

const std::vector<Recorded>& Hard(int which) {
  static const std::vector<Recorded> straight = RecordUnsafe(0, 30, 4000);
  static const std::vector<Recorded> potential = RecordUnsafe(1, 100, 4000);
  return which == 0 ? straight : potential;
}

void RunOn(benchmark::State& bench, const std::vector<Recorded>& states,
           vp::safety::SafetyConfig config) {
  const auto& model = PaperModel();
  vp::safety::SafetyLayer layer(std::make_unique<vp::planners::StraightController>(), config);
  std::size_t k = 0;
  for (auto _ : bench) {
    const Recorded& rec = states[k++ % states.size()];
    benchmark::DoNotOptimize(layer.Project(model, rec.state, rec.uav, rec.nominal));
  }
  const auto& st = layer.stats();
  const double n = double(st.uav_steps);
  for (int p = 0; p < vp::safety::kNumProjectionPaths; ++p) {
    if (st.paths[p] > 0) {
      bench.counters[vp::safety::ToString(vp::safety::ProjectionPath(p))] = st.paths[p] / n;
    }
  }
  if (st.solver_calls() > 0) {
    bench.counters["iterations"] = double(st.ipopt_iterations) / st.solver_calls();
  }
  std::vector<float> latency = st.latency_ms;
  std::sort(latency.begin(), latency.end());
  bench.counters["p50_us"] = 1e3 * latency[latency.size() / 2];
  bench.counters["p99_us"] = 1e3 * latency[latency.size() * 99 / 100];
  bench.counters["states"] = double(states.size());
}

void BM_ProjectSafe(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::EpisodeState s;
  vp::core::ResetEpisode(model, 1, 0, &s);
  vp::safety::SafetyLayer layer(std::make_unique<vp::planners::StraightController>());
  const Vec3 hover = Vec3::Zero();
  for (auto _ : bench) benchmark::DoNotOptimize(layer.Project(model, s, 0, hover));
}
BENCHMARK(BM_ProjectSafe);

// The modes of the head-to-head (range(1) indexes this list).
const char* const kModes[] = {"ipopt", "ipopt,braking_decel=0.5", "cbf"};

void ModeArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"inner", "mode"});
  for (int inner : {0, 1}) {
    for (int mode = 0; mode < 3; ++mode) b->Args({inner, mode});
  }
}

void BM_ProjectRecorded(benchmark::State& bench) {
  bench.SetLabel(kModes[bench.range(1)]);
  RunOn(bench, Hard(static_cast<int>(bench.range(0))),
        *vp::safety::ParseSafetySpec(kModes[bench.range(1)]));
}
BENCHMARK(BM_ProjectRecorded)->Apply(ModeArgs)->Unit(benchmark::kMicrosecond);

void BM_IpoptRecorded(benchmark::State& bench) {
  bench.SetLabel(kModes[bench.range(1)]);
  vp::safety::SafetyConfig config = *vp::safety::ParseSafetySpec(kModes[bench.range(1)]);
  config.analytic_projection = false;
  RunOn(bench, Hard(static_cast<int>(bench.range(0))), config);
}
BENCHMARK(BM_IpoptRecorded)->Apply(ModeArgs)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
