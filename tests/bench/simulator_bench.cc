// Env steps per second of the paper scenario (6 UAVs, 4 NCEs) on one core.
//   BM_Step/RandomActions    the simulator alone, uniform random commands in the a_max ball
//   BM_Step/Straight         the same with the `straight` controller's cost included
//   BM_VectorEnv/N           N environments stepped together (per env step)
//   BM_Observation           building the DeepSet observation of all UAVs of a step
// Episodes reset automatically, so resets are part of the figure.

#include "core/observation.h"
#include "core/simulator.h"
#include "core/vector_env.h"
#include "planners/reactive.h"

#include <benchmark/benchmark.h>

namespace {

using vp::core::Vec3;

const vp::core::Model& PaperModel() {
  static const vp::core::Model model = vp::core::Model::Load("data/scenarios/paper.yaml");
  return model;
}

void FillRandom(vp::core::Rng* rng, double a_max, std::vector<Vec3>* actions) {
  for (Vec3& a : *actions) {
    a = Vec3(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1)) * a_max;
  }
}

void BM_StepRandomActions(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::EpisodeState s;
  vp::core::StepResult r;
  std::int64_t episode = 0;
  vp::core::ResetEpisode(model, 1, episode, &s);
  vp::core::Rng rng(42);
  std::vector<Vec3> actions(model.config().num_uavs);
  // Random commands are drawn up front in blocks so their cost stays out of the figure.
  std::vector<std::vector<Vec3>> block(1024, actions);
  for (auto& b : block) FillRandom(&rng, model.config().a_max, &b);
  std::size_t k = 0;
  for (auto _ : bench) {
    vp::core::Step(model, block[k++ & 1023], &s, &r);
    if (s.done) vp::core::ResetEpisode(model, 1, ++episode, &s);
  }
  bench.SetItemsProcessed(bench.iterations());
  bench.counters["env_steps_per_s"] = benchmark::Counter(double(bench.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepRandomActions);

void BM_StepStraight(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::EpisodeState s;
  vp::core::StepResult r;
  std::int64_t episode = 0;
  vp::core::ResetEpisode(model, 1, episode, &s);
  vp::planners::StraightController straight;
  std::vector<Vec3> actions(model.config().num_uavs);
  for (auto _ : bench) {
    straight.Act(model, s, nullptr, &actions);
    vp::core::Step(model, actions, &s, &r);
    if (s.done) vp::core::ResetEpisode(model, 1, ++episode, &s);
  }
  bench.counters["env_steps_per_s"] = benchmark::Counter(double(bench.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepStraight);

void BM_StepPotential(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::EpisodeState s;
  vp::core::StepResult r;
  std::int64_t episode = 0;
  vp::core::ResetEpisode(model, 1, episode, &s);
  vp::planners::PotentialController potential;
  potential.BeginEpisode(model, s);
  std::vector<Vec3> actions(model.config().num_uavs);
  for (auto _ : bench) {
    potential.Act(model, s, nullptr, &actions);
    vp::core::Step(model, actions, &s, &r);
    if (s.done) {
      vp::core::ResetEpisode(model, 1, ++episode, &s);
      potential.BeginEpisode(model, s);
    }
  }
  bench.counters["env_steps_per_s"] = benchmark::Counter(double(bench.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepPotential);

void BM_VectorEnv(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::VectorEnv venv(model, 1, static_cast<int>(bench.range(0)));
  vp::core::Rng rng(42);
  for (auto& a : venv.actions()) FillRandom(&rng, model.config().a_max, &a);
  std::int64_t steps = 0;
  for (auto _ : bench) steps += venv.Step();
  bench.counters["env_steps_per_s"] = benchmark::Counter(double(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VectorEnv)->Arg(1)->Arg(16)->Arg(64);

void BM_Observation(benchmark::State& bench) {
  const auto& model = PaperModel();
  vp::core::EpisodeState s;
  vp::core::ResetEpisode(model, 1, 0, &s);
  vp::core::Observation obs;
  for (auto _ : bench) {
    vp::core::BuildObservation(model, s, &obs);
    benchmark::DoNotOptimize(obs.entities.data());
  }
  bench.counters["agents_per_s"] = benchmark::Counter(double(bench.iterations()) * s.uavs.size(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Observation);

}  // namespace

BENCHMARK_MAIN();
