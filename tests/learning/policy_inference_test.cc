// PolicyInference, and training's forward from PolicyInputBuilder's inputs, against
// PolicyNet::Forward, bit for bit: every encoder and pooling, with and without the canonical
// frame and NNO's presence flags, trained-like normaliser statistics, batches of 1 to 4 096
// agents, some of whom see nothing (LibTorch's vector and scalar paths split at other places
// for each).

#include "core/observation.h"
#include "core/simulator.h"
#include "learning/policy_inference.h"
#include "learning/policy_net.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstring>
#include <string>

namespace vp::learning {
namespace {

// Agents of mid-flight paper-scenario states: UAVs moved part of the way to their pads, so
// they see the structure, each other and the NCEs at several counts.
core::Observation Observations(double range) {
  const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  core::Observation obs;
  obs.Clear();
  core::ObservationOptions options;
  options.sensing_range = range;
  for (int e = 0; e < 60; ++e) {
    core::EpisodeState s;
    core::ResetEpisode(model, 5, e, &s);
    const double w = (e % 10) / 10.0;
    for (auto& u : s.uavs) {
      u.p = (1.0 - w) * u.p + w * u.mission.destination;
      u.v = core::Vec3(0.3 * (e % 3) - 0.3, 0.2, -0.1 * (e % 4));
    }
    for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) core::AppendAgentObservation(model, s, i, &obs, options);
    // Every fifth state also as seen with a range too short to see anything.
    if (e % 5 == 0) {
      core::ObservationOptions blind = options;
      blind.sensing_range = 1e-3;
      core::AppendAgentObservation(model, s, 0, &obs, blind);
    }
  }
  // The cases the inputs must handle: agents that see nothing, and more entities than NNO's slots.
  int empty = 0, crowded = 0;
  for (int a = 0; a < obs.num_agents; ++a) {
    empty += obs.num_entities(a) == 0;
    crowded += obs.num_entities(a) > NetConfig().nno_k;
  }
  EXPECT_GT(empty, 0) << "range " << range;
  EXPECT_GT(crowded, 0) << "range " << range;
  return obs;
}

// The contract between the two forward passes: every output within kTolerance of the other,
// relative to the larger magnitude (absolute below 1). They run the same float operations in
// the same order, so on this machine they agree bit for bit; the tolerance keeps the test
// true on other BLAS builds and CPUs, where the sgemm kernels may round otherwise.
constexpr double kTolerance = 1e-5;

bool Agree(const float* a, const float* b, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const double scale = std::max({1.0, std::abs(double(a[i])), std::abs(double(b[i]))});
    if (!(std::abs(double(a[i]) - double(b[i])) <= kTolerance * scale)) return false;
  }
  return true;
}

struct Case {
  std::string name;
  EncoderKind encoder;
  Pooling pooling;
  bool canonical, presence;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class PolicyInferenceTest : public ::testing::TestWithParam<Case> {};

constexpr double kRange = 3.0;  // m

// The case's net with normaliser statistics from `obs` and weights away from the
// initialiser's (its small last actor layer would hide differences).
PolicyNet TrainedLikeNet(const Case& c, std::uint64_t seed, const core::Observation& obs) {
  NetConfig config;
  config.encoder = c.encoder;
  config.pooling = c.pooling;
  config.canonical_frame = c.canonical;
  config.nno_presence = c.presence;
  config.sensing_range = kRange;
  torch::manual_seed(seed);
  PolicyNet net(config);
  net->UpdateNormalizer(MakeBatch(obs));
  torch::NoGradGuard no_grad;
  for (auto& p : net->parameters()) p.add_(torch::randn_like(p) * 0.3);
  return net;
}

TEST_P(PolicyInferenceTest, AgreesWithTheLibTorchForward) {
  const Case& c = GetParam();
  torch::NoGradGuard no_grad;
  const core::Observation obs = Observations(kRange);
  ASSERT_GT(obs.num_agents, 300);
  PolicyNet net = TrainedLikeNet(c, 7, obs);
  PolicyInference fast(net);
  std::vector<float> mean, value;
  int compared = 0;
  // Up to re-evaluation's chunk of 4 096 rows (agents repeat past the observation's).
  for (int n : {1, 2, 3, 7, 16, 17, 48, 96, 300, 1024, 4096}) {
    for (int start : {0, 5, 41}) {
      if (n > 300 && start > 0) continue;
      std::vector<int> rows(n);
      for (int r = 0; r < n; ++r) rows[r] = (start + 3 * r) % obs.num_agents;
      const auto [m, v] = net->Forward(MakeBatch(obs, rows));
      const torch::Tensor mc = m.contiguous(), vc = v.contiguous();
      fast.Forward(obs, rows, &mean, &value);
      ASSERT_EQ(mean.size(), std::size_t(3 * n));
      ASSERT_EQ(value.size(), std::size_t(n));
      EXPECT_TRUE(Agree(mean.data(), mc.data_ptr<float>(), 3 * n)) << c.name << " rows " << n << " from " << start;
      EXPECT_TRUE(Agree(value.data(), vc.data_ptr<float>(), n)) << c.name << " rows " << n << " from " << start;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 29);
}

// Gradients of every parameter under a loss that weighs each output differently.
std::vector<torch::Tensor> LossGradients(PolicyNet& net, const torch::Tensor& mean, const torch::Tensor& value) {
  const torch::Tensor wm = torch::linspace(-1.0, 2.0, mean.numel()).view(mean.sizes());
  const torch::Tensor wv = torch::linspace(0.5, -1.5, value.numel());
  const torch::Tensor loss = (mean * wm).sum() + (value * wv).pow(2).sum();
  return torch::autograd::grad({loss}, net->parameters(), /*grad_outputs=*/{}, /*retain_graph=*/false,
                               /*create_graph=*/false, /*allow_unused=*/true);
}

// Training's forward from built inputs: the same outputs and gradients, within the tolerance.
TEST_P(PolicyInferenceTest, BuiltInputsGiveTheSameOutputsAndGradientsWithinTheTolerance) {
  const core::Observation obs = Observations(kRange);
  PolicyNet net = TrainedLikeNet(GetParam(), 11, obs);
  const PolicyInputBuilder builder(net);
  PolicyInputs inputs;
  int compared = 0;
  // Growing and shrinking: the builder reuses the buffers.
  for (int n : {1, 17, 128, 300, 40}) {
    std::vector<int> rows(n);
    for (int r = 0; r < n; ++r) rows[r] = (7 + 5 * r) % obs.num_agents;
    const auto [m0, v0] = net->Forward(MakeBatch(obs, rows));
    const std::vector<torch::Tensor> g0 = LossGradients(net, m0, v0);
    builder.Build(obs, rows, &inputs);
    const auto [m1, v1] = net->Forward(inputs);
    const std::vector<torch::Tensor> g1 = LossGradients(net, m1, v1);
    ASSERT_EQ(m1.sizes(), m0.sizes());
    ASSERT_EQ(v1.sizes(), v0.sizes());
    EXPECT_TRUE(Agree(m1.contiguous().data_ptr<float>(), m0.contiguous().data_ptr<float>(), 3 * n)) << n;
    EXPECT_TRUE(Agree(v1.contiguous().data_ptr<float>(), v0.contiguous().data_ptr<float>(), n)) << n;
    ASSERT_EQ(g1.size(), g0.size());
    for (std::size_t i = 0; i < g0.size(); ++i) {
      ASSERT_EQ(g0[i].defined(), g1[i].defined()) << "parameter " << i;
      if (!g0[i].defined()) continue;
      const torch::Tensor a = g0[i].contiguous(), b = g1[i].contiguous();
      EXPECT_TRUE(Agree(a.data_ptr<float>(), b.data_ptr<float>(), a.numel())) << "parameter " << i << ", " << n << " rows";
      if (n >= 17) {
        EXPECT_GT(a.abs().sum().item<double>(), 0.0) << "parameter " << i << " has no gradient";
      }
    }
    ++compared;
  }
  EXPECT_EQ(compared, 5);
}

INSTANTIATE_TEST_SUITE_P(
    Architectures, PolicyInferenceTest,
    ::testing::Values(Case{"dream_mean", EncoderKind::kDeepSet, Pooling::kMean, false, false},
                      Case{"dream_sum", EncoderKind::kDeepSet, Pooling::kSum, false, false},
                      Case{"dream_max", EncoderKind::kDeepSet, Pooling::kMax, false, false},
                      Case{"dream_canonical", EncoderKind::kDeepSet, Pooling::kMean, true, false},
                      Case{"dream_canonical_sum", EncoderKind::kDeepSet, Pooling::kSum, true, false},
                      Case{"dream_canonical_max", EncoderKind::kDeepSet, Pooling::kMax, true, false},
                      Case{"nno", EncoderKind::kNno, Pooling::kMean, false, false},
                      Case{"nno_presence", EncoderKind::kNno, Pooling::kMean, false, true},
                      Case{"nno_canonical_presence", EncoderKind::kNno, Pooling::kMean, true, true}),
    [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

// No agents at all: empty outputs (a step after every UAV has landed).
TEST(PolicyInferenceEmptyTest, NoAgents) {
  torch::NoGradGuard no_grad;
  core::Observation obs;
  obs.Clear();
  for (EncoderKind kind : {EncoderKind::kDeepSet, EncoderKind::kNno}) {
    NetConfig config;
    config.encoder = kind;
    config.canonical_frame = true;
    PolicyNet net(config);
    PolicyInference fast(net);
    std::vector<float> mean = {1.0f}, value = {1.0f};
    fast.Forward(obs, {}, &mean, &value);
    EXPECT_TRUE(mean.empty()) << ToString(kind);
    EXPECT_TRUE(value.empty()) << ToString(kind);
    PolicyInputs inputs;
    PolicyInputBuilder(net).Build(obs, {}, &inputs);
    const auto [m, v] = net->Forward(inputs);
    EXPECT_EQ(m.sizes(), (std::vector<std::int64_t>{0, 3})) << ToString(kind);
    EXPECT_EQ(v.numel(), 0) << ToString(kind);
  }
}

// A UAV that sees nothing: DeepSet's zero embedding, NNO's empty slots.
TEST(PolicyInferenceEmptyTest, AnAgentWithoutEntities) {
  torch::NoGradGuard no_grad;
  core::Observation obs;
  obs.Clear();
  obs.num_agents = 1;
  obs.agent_uav = {0};
  obs.ego = {1.0f, -2.0f, 0.5f, 3.0f, 1.0f, 2.0f, 0.1f, 0.0f, -0.2f};
  obs.entity_offset = {0, 0};
  for (EncoderKind kind : {EncoderKind::kDeepSet, EncoderKind::kNno}) {
    NetConfig config;
    config.encoder = kind;
    torch::manual_seed(3);
    PolicyNet net(config);
    const auto [m, v] = net->Forward(MakeBatch(obs));
    PolicyInference fast(net);
    std::vector<float> mean, value;
    fast.Forward(obs, {0}, &mean, &value);
    EXPECT_TRUE(Agree(mean.data(), m.contiguous().data_ptr<float>(), 3)) << ToString(kind);
    EXPECT_TRUE(Agree(value.data(), v.contiguous().data_ptr<float>(), 1)) << ToString(kind);
    // Training's forward from built inputs, with no entity at all in the batch: the same
    // outputs and gradients (a DeepSet's encoder gets none).
    PolicyInputs inputs;
    PolicyInputBuilder(net).Build(obs, {0}, &inputs);
    const auto [m1, v1] = net->Forward(inputs);
    EXPECT_TRUE(Agree(m1.contiguous().data_ptr<float>(), m.contiguous().data_ptr<float>(), 3)) << ToString(kind);
    EXPECT_TRUE(Agree(v1.contiguous().data_ptr<float>(), v.contiguous().data_ptr<float>(), 1)) << ToString(kind);
    torch::AutoGradMode grad_mode(true);
    const auto [m2, v2] = net->Forward(MakeBatch(obs));
    const std::vector<torch::Tensor> g0 = LossGradients(net, m2, v2);
    const auto [m3, v3] = net->Forward(inputs);
    const std::vector<torch::Tensor> g1 = LossGradients(net, m3, v3);
    ASSERT_EQ(g0.size(), g1.size());
    for (std::size_t i = 0; i < g0.size(); ++i) {
      ASSERT_EQ(g0[i].defined(), g1[i].defined()) << ToString(kind) << " parameter " << i;
      if (!g0[i].defined()) continue;
      const torch::Tensor a = g0[i].contiguous(), b = g1[i].contiguous();
      EXPECT_TRUE(Agree(a.data_ptr<float>(), b.data_ptr<float>(), a.numel())) << ToString(kind) << " parameter " << i;
    }
  }
}

}  // namespace
}  // namespace vp::learning
