// Policy inference latency and PPO update throughput (LibTorch, one intra-op thread).
//   BM_PolicyInference/<encoder>/<agents>/<range_dm>/<impl>: one forward pass (mean action) for
//     `agents` UAVs of a paper-scenario state; counters p50_us_per_uav / p99_us_per_uav over
//     all iterations, and per-UAV time. range_dm = sensing range in decimetres; impl 0 the
//     LibTorch forward, 1 PolicyInference (the same bits).
//   BM_PpoUpdate/<encoder>/<minibatch>/<shards> and BM_SgemmAtUpdateShapes/...: the trainer's
//     PPO update and the bare matrix products at its shapes (see below).

#include "core/observation.h"
#include "core/simulator.h"
#include "learning/data_parallel.h"
#include "learning/policy_inference.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"

#include <cblas.h>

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
  const bool fast = bench.range(3) == 1;
  torch::manual_seed(1);
  vp::learning::PolicyNet net(c);
  net->eval();
  vp::learning::PolicyInference inference(net);
  const int agents = static_cast<int>(bench.range(1));
  const vp::core::Observation obs = Observations(c.sensing_range, 1);
  std::vector<int> rows(agents);
  for (int a = 0; a < agents; ++a) rows[a] = a % obs.num_agents;
  torch::NoGradGuard no_grad;
  std::vector<float> mean, value;
  std::vector<double> us;
  for (auto _ : bench) {
    const auto t0 = std::chrono::steady_clock::now();
    if (fast) {
      inference.Forward(obs, rows, &mean, &value);
      benchmark::DoNotOptimize(mean.data());
    } else {
      const auto out = net->Forward(vp::learning::MakeBatch(obs, rows)).first;
      benchmark::DoNotOptimize(out.data_ptr<float>());
    }
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / agents);
  }
  std::sort(us.begin(), us.end());
  bench.counters["p50_us_per_uav"] = us[us.size() / 2];
  bench.counters["p99_us_per_uav"] = us[static_cast<std::size_t>(0.99 * (us.size() - 1))];
  int entities = 0;
  for (int a : rows) entities += obs.num_entities(a);
  bench.counters["entities_per_uav"] = double(entities) / agents;
}
// impl 0: PolicyNet::Forward (LibTorch); 1: PolicyInference, what rollouts and controllers run.
BENCHMARK(BM_PolicyInference)
    ->ArgsProduct({{0, 1}, {1, 6, 96}, {15, 30}, {0, 1}})
    ->ArgNames({"encoder", "agents", "range_dm", "impl"});

// ---- The PPO update against the machine's limit -------------------------------------------
// One Linear layer's products in an update: forward Y = X W^T (M x N), backward dW = dY^T X and,
// when the layer's input needs a gradient, dX = dY W. Biases and element-wise work are left out
// of the count: they are what the update adds to its products.
struct Gemm {
  int m, k, n;
  bool input_grad;
  double Flops() const { return 2.0 * m * k * n * (input_grad ? 3 : 2); }
};

// The products of one forward + backward pass of the net on `rows` agents seeing `entities`.
std::vector<Gemm> UpdateGemms(const vp::learning::NetConfig& c, int rows, int entities) {
  const int h1 = c.hidden1, h2 = c.hidden2;
  std::vector<Gemm> g;
  int head_in = vp::core::kEgoFeatures;
  bool head_input_grad = false;
  if (c.encoder == EncoderKind::kDeepSet) {
    g.push_back({entities, 6 + vp::core::kEntityFeatures, h1, false});
    g.push_back({entities, h1, h2, true});
    g.push_back({entities, h2, c.embedding, true});
    head_in += c.embedding;
    head_input_grad = true;  // the embedding feeds the heads
  } else {
    head_in += c.nno_k * vp::core::kEntityFeatures;
  }
  for (int out : {3, 1}) {  // actor, critic
    g.push_back({rows, head_in, h1, head_input_grad});
    g.push_back({rows, h1, h2, true});
    g.push_back({rows, h2, out, true});
  }
  return g;
}

double TotalFlops(const std::vector<Gemm>& gemms) {
  double f = 0.0;
  for (const Gemm& g : gemms) f += g.Flops();
  return f;
}

// A PPO rollout of `samples` agent rows from the mid-episode states, with made-up returns.
vp::learning::Rollout MakeRollout(double range, int samples) {
  vp::learning::Rollout r;
  const vp::core::Observation all = Observations(range, (samples + 5) / 6);
  r.obs.Clear();
  vp::core::Rng rng(7);
  for (int a = 0; a < samples; ++a) {
    const int src = a % all.num_agents;
    r.obs.agent_uav.push_back(all.agent_uav[src]);
    r.obs.ego.insert(r.obs.ego.end(), all.ego_of(src), all.ego_of(src) + vp::core::kEgoFeatures);
    const int n = all.num_entities(src);
    if (n > 0) {
      r.obs.entities.insert(r.obs.entities.end(), all.entity(src, 0), all.entity(src, 0) + n * vp::core::kEntityFeatures);
    }
    r.obs.entity_offset.push_back(r.obs.entity_offset.back() + n);
    ++r.obs.num_agents;
    for (int d = 0; d < 3; ++d) r.actions.push_back(static_cast<float>(rng.Normal()));
    r.logp.push_back(-3.0f);
    r.value.push_back(static_cast<float>(rng.Normal()));
    r.advantage.push_back(static_cast<float>(rng.Normal()));
    r.returns.push_back(static_cast<float>(rng.Normal()));
  }
  return r;
}

// BM_PpoUpdate/<encoder>/<minibatch>/<shards>: one epoch of the trainer's own PpoUpdate
// (forward, loss, backward, gradient clipping, Adam) over a rollout of 4096 agent samples of
// mid-episode states at sensing range 1.5 m, the minibatch split into `shards` threads.
// Counters: agent samples per second (items), entities per agent, and the achieved GFLOP/s of
// the update's matrix products (UpdateGemms), to compare with BM_SgemmAtUpdateShapes.
constexpr int kRolloutSamples = 4096;

void BM_PpoUpdate(benchmark::State& bench) {
  vp::learning::SetComputeThreads(1);
  vp::learning::NetConfig c;
  c.encoder = static_cast<EncoderKind>(bench.range(0));
  c.sensing_range = 1.5;
  torch::manual_seed(1);
  vp::learning::PolicyNet net(c);
  vp::learning::ShardedAdam opt(net->parameters(), torch::optim::AdamOptions(1e-5), static_cast<int>(bench.range(2)));
  vp::learning::ShardedAdam critic_opt(net->critic_parameters(), torch::optim::AdamOptions(1e-5), static_cast<int>(bench.range(2)));
  const vp::learning::Rollout r = MakeRollout(c.sensing_range, kRolloutSamples);
  vp::learning::PpoSettings s;
  s.epochs = 1;
  s.minibatch = static_cast<int>(bench.range(1));
  s.shards = static_cast<int>(bench.range(2));
  vp::core::Rng rng(3);
  for (auto _ : bench) {
    const vp::learning::PpoStats stats = vp::learning::PpoUpdate(net, opt, critic_opt, r, s, &rng);
    benchmark::DoNotOptimize(stats.minibatches);
  }
  const int entities = r.obs.entity_offset.back();
  bench.SetItemsProcessed(bench.iterations() * kRolloutSamples);
  bench.counters["entities_per_agent"] = double(entities) / kRolloutSamples;
  bench.counters["GFLOPs"] = benchmark::Counter(
      TotalFlops(UpdateGemms(c, kRolloutSamples, entities)) * 1e-9 * bench.iterations(),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PpoUpdate)
    ->ArgsProduct({{0, 1}, {256, 512}, {1, 2}})
    ->ArgNames({"encoder", "minibatch", "shards"})
    ->UseRealTime();

// BM_SgemmAtUpdateShapes/<encoder>/<minibatch>/<shards>: the same products as BM_PpoUpdate
// (same M, K, N per minibatch and shard, transposes as LibTorch's Linear uses them) straight
// through cblas_sgemm, one BLAS thread per shard: the machine's limit for this work.
void BM_SgemmAtUpdateShapes(benchmark::State& bench) {
  vp::learning::SetComputeThreads(1);
  vp::learning::NetConfig c;
  c.encoder = static_cast<EncoderKind>(bench.range(0));
  c.sensing_range = 1.5;
  const int minibatch = static_cast<int>(bench.range(1));
  const int shards = static_cast<int>(bench.range(2));
  const vp::learning::Rollout r = MakeRollout(c.sensing_range, kRolloutSamples);
  const double entities_per_agent = double(r.obs.entity_offset.back()) / kRolloutSamples;
  const int rows = minibatch / shards;
  const std::vector<Gemm> gemms = UpdateGemms(c, rows, static_cast<int>(rows * entities_per_agent));
  struct Buffers { std::vector<float> x, w, y, dx, dw; };
  std::vector<std::vector<Buffers>> buffers(shards, std::vector<Buffers>(gemms.size()));
  for (auto& per_shard : buffers) {
    for (std::size_t i = 0; i < gemms.size(); ++i) {
      const Gemm& g = gemms[i];
      per_shard[i] = {std::vector<float>(std::size_t(g.m) * g.k, 0.5f), std::vector<float>(std::size_t(g.n) * g.k, 0.25f),
                      std::vector<float>(std::size_t(g.m) * g.n, 0.0f), std::vector<float>(std::size_t(g.m) * g.k, 0.0f),
                      std::vector<float>(std::size_t(g.n) * g.k, 0.0f)};
    }
  }
  const int minibatches = kRolloutSamples / minibatch;
  auto run = [&](int k) {
    for (int mb = 0; mb < minibatches; ++mb) {
      for (std::size_t i = 0; i < gemms.size(); ++i) {
        const Gemm& g = gemms[i];
        Buffers& b = buffers[k][i];
        // Y (m x n) = X (m x k) W^T (W: n x k)
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, g.m, g.n, g.k, 1.0f, b.x.data(), g.k,
                    b.w.data(), g.k, 0.0f, b.y.data(), g.n);
        // dW (n x k) = dY^T (n x m) X (m x k)
        cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, g.n, g.k, g.m, 1.0f, b.y.data(), g.n,
                    b.x.data(), g.k, 0.0f, b.dw.data(), g.k);
        // dX (m x k) = dY (m x n) W (n x k)
        if (g.input_grad) {
          cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, g.m, g.k, g.n, 1.0f, b.y.data(), g.n,
                      b.w.data(), g.k, 0.0f, b.dx.data(), g.k);
        }
      }
    }
  };
  for (auto _ : bench) vp::learning::RunShards(shards, run);
  bench.SetItemsProcessed(bench.iterations() * std::int64_t(minibatches) * rows * shards);
  bench.counters["entities_per_agent"] = entities_per_agent;
  bench.counters["GFLOPs"] = benchmark::Counter(
      TotalFlops(gemms) * shards * minibatches * 1e-9 * bench.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SgemmAtUpdateShapes)
    ->ArgsProduct({{0, 1}, {256, 512}, {1, 2}})
    ->ArgNames({"encoder", "minibatch", "shards"})
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
