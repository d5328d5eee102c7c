// Policy inference latency and PPO update throughput (LibTorch, one intra-op thread).
//   BM_PolicyInference/<encoder>/<agents>/<range_dm>: one forward pass (mean action) for
//     `agents` UAVs of a paper-scenario state; counters p50_us_per_uav / p99_us_per_uav over
//     all iterations, and per-UAV time. range_dm = sensing range in decimetres.
//   BM_PpoMinibatch/<encoder>/<minibatch>: forward + backward + Adam step on a minibatch of
//     real observations; items = agent samples per second.

#include "core/observation.h"
#include "core/simulator.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

namespace {

using vp::learning::EncoderKind;

const vp::core::Model& PaperModel() {
  static const vp::core::Model model = vp::core::Model::Load("data/scenarios/paper.yaml");
  return model;
}

// Agents of several mid-episode states (UAVs moved towards the vertiport so they see it).
vp::core::Observation Observations(double range, int copies) {
  vp::core::Observation obs;
  obs.Clear();
  vp::core::ObservationOptions options;
  options.sensing_range = range;
  for (int e = 0; e < copies; ++e) {
    vp::core::EpisodeState s;
    vp::core::ResetEpisode(PaperModel(), 3, e, &s);
    for (auto& u : s.uavs) u.p = 0.5 * (u.p + u.mission.destination);
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
      vp::core::AppendAgentObservation(PaperModel(), s, i, &obs, options);
    }
  }
  return obs;
}

void BM_PolicyInference(benchmark::State& bench) {
  torch::set_num_threads(1);
  vp::learning::NetConfig c;
  c.encoder = static_cast<EncoderKind>(bench.range(0));
  c.sensing_range = bench.range(2) / 10.0;
  torch::manual_seed(1);
  vp::learning::PolicyNet net(c);
  net->eval();
  const int agents = static_cast<int>(bench.range(1));
  const vp::core::Observation obs = Observations(c.sensing_range, 1);
  std::vector<int> rows(agents);
  for (int a = 0; a < agents; ++a) rows[a] = a % obs.num_agents;
  torch::NoGradGuard no_grad;
  std::vector<double> us;
  for (auto _ : bench) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto out = net->Forward(vp::learning::MakeBatch(obs, rows)).first;
    benchmark::DoNotOptimize(out.data_ptr<float>());
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / agents);
  }
  std::sort(us.begin(), us.end());
  bench.counters["p50_us_per_uav"] = us[us.size() / 2];
  bench.counters["p99_us_per_uav"] = us[static_cast<std::size_t>(0.99 * (us.size() - 1))];
  int entities = 0;
  for (int a : rows) entities += obs.num_entities(a);
  bench.counters["entities_per_uav"] = double(entities) / agents;
}
BENCHMARK(BM_PolicyInference)
    ->ArgsProduct({{0, 1}, {1, 6}, {15, 30}})
    ->ArgNames({"encoder", "agents", "range_dm"});

void BM_PpoMinibatch(benchmark::State& bench) {
  torch::set_num_threads(1);
  vp::learning::NetConfig c;
  c.encoder = static_cast<EncoderKind>(bench.range(0));
  c.sensing_range = 1.5;
  torch::manual_seed(1);
  vp::learning::PolicyNet net(c);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-4));
  const int m = static_cast<int>(bench.range(1));
  const vp::core::Observation obs = Observations(c.sensing_range, (m + 5) / 6);
  std::vector<int> rows(m);
  for (int a = 0; a < m; ++a) rows[a] = a % obs.num_agents;
  const torch::Tensor u = torch::randn({m, 3}), logp_old = torch::zeros({m});
  const torch::Tensor adv = torch::randn({m}), ret = torch::randn({m});
  for (auto _ : bench) {
    auto [mean, value] = net->Forward(vp::learning::MakeBatch(obs, rows));
    const auto logp = vp::learning::GaussianLogProb(u, mean, net->log_std);
    const auto loss = vp::learning::ComputePpoLoss(logp, logp_old, adv, value, ret, net->log_std,
                                                   0.2, 0.5, 0.01);
    opt.zero_grad();
    loss.total.backward();
    opt.step();
  }
  bench.SetItemsProcessed(bench.iterations() * m);
}
BENCHMARK(BM_PpoMinibatch)->ArgsProduct({{0, 1}, {64, 256}})->ArgNames({"encoder", "minibatch"});

}  // namespace

BENCHMARK_MAIN();
