// Networks, PPO pieces, policy files and training of learning/ (one TU: torch is slow to compile).

#include "core/demonstrations.h"
#include "base/config_reader.h"
#include "base/crc32.h"
#include "learning/behaviour_cloning.h"
#include "learning/learned_controller.h"
#include "learning/policy_file.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"
#include "learning/trainer.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <fstream>
#include <numeric>
#include <unistd.h>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;

// An observation of `n` agents with random features and the given entity counts.
core::Observation RandomObservation(const std::vector<int>& counts, std::uint64_t seed) {
  core::Rng rng(seed);
  core::Observation obs;
  obs.Clear();
  for (std::size_t a = 0; a < counts.size(); ++a) {
    obs.agent_uav.push_back(static_cast<int>(a));
    for (int f = 0; f < core::kEgoFeatures; ++f) obs.ego.push_back(static_cast<float>(rng.Uniform(-2, 2)));
    for (int k = 0; k < counts[a] * core::kEntityFeatures; ++k) {
      obs.entities.push_back(static_cast<float>(rng.Uniform(-2, 2)));
    }
    obs.entity_offset.push_back(obs.entity_offset.back() + counts[a]);
    ++obs.num_agents;
  }
  return obs;
}

// The same observation with agent `a`'s entities reversed and rotated.
core::Observation Permuted(const core::Observation& in, int a) {
  core::Observation out = in;
  const int n = in.num_entities(a);
  for (int k = 0; k < n; ++k) {
    const int src = (n - 1 - k + 2) % n;
    std::copy(in.entity(a, src), in.entity(a, src) + core::kEntityFeatures,
              out.entities.begin() + (out.entity_offset[a] + k) * core::kEntityFeatures);
  }
  return out;
}

PolicyNet DeepSetNet(Pooling pooling) {
  torch::manual_seed(3);
  NetConfig c;
  c.pooling = pooling;
  return PolicyNet(c);
}

class DeepSetPoolingTest : public ::testing::TestWithParam<Pooling> {};

TEST_P(DeepSetPoolingTest, EmbeddingIsPermutationInvariant) {
  PolicyNet net = DeepSetNet(GetParam());
  torch::NoGradGuard no_grad;
  const core::Observation obs = RandomObservation({7, 3, 12}, 1);
  const torch::Tensor a = net->Embed(MakeBatch(obs));
  const torch::Tensor b = net->Embed(MakeBatch(Permuted(Permuted(obs, 0), 2)));
  const double scale = std::max(1.0, a.abs().max().item<double>());
  EXPECT_LT((a - b).abs().max().item<double>(), 1e-6 * scale);
  EXPECT_GT(a.abs().max().item<double>(), 1e-3);  // not trivially zero
}

TEST_P(DeepSetPoolingTest, OtherAgentsInTheBatchNeverChangeAnEmbedding) {
  // Batching agents with other set sizes is DeepSet's form of padding: it must not matter.
  PolicyNet net = DeepSetNet(GetParam());
  torch::NoGradGuard no_grad;
  const core::Observation obs = RandomObservation({5, 0, 19, 1}, 2);
  const torch::Tensor together = net->Embed(MakeBatch(obs));
  for (int a = 0; a < obs.num_agents; ++a) {
    const torch::Tensor alone = net->Embed(MakeBatch(obs, {a}));
    // 1e-6 relative: a sum over 19 entities carries float rounding of its own magnitude.
    const double scale = std::max(1.0, alone.abs().max().item<double>());
    EXPECT_LT((together[a] - alone[0]).abs().max().item<double>(), 1e-6 * scale) << "agent " << a;
  }
}

TEST_P(DeepSetPoolingTest, EmptySetHasADefinedEmbedding) {
  PolicyNet net = DeepSetNet(GetParam());
  torch::NoGradGuard no_grad;
  const core::Observation obs = RandomObservation({0, 0}, 3);
  const torch::Tensor e = net->Embed(MakeBatch(obs));
  EXPECT_TRUE(torch::isfinite(e).all().item<bool>());
  EXPECT_EQ(e.abs().max().item<double>(), 0.0);
  auto [mean, value] = net->Forward(MakeBatch(obs));
  EXPECT_TRUE(torch::isfinite(mean).all().item<bool>());
  EXPECT_TRUE(torch::isfinite(value).all().item<bool>());
}

std::string PoolingName(const ::testing::TestParamInfo<Pooling>& info) {
  static const char* const kNames[] = {"Mean", "Sum", "Max"};
  return kNames[static_cast<int>(info.param)];
}

INSTANTIATE_TEST_SUITE_P(Poolings, DeepSetPoolingTest,
                         ::testing::Values(Pooling::kMean, Pooling::kSum, Pooling::kMax),
                         PoolingName);

TEST(NnoTest, KeepsTheKNearestInOrderAndZeroPads) {
  torch::manual_seed(4);
  NetConfig c;
  c.encoder = EncoderKind::kNno;
  c.nno_k = 5;
  PolicyNet net(c);
  torch::NoGradGuard no_grad;
  // Agent 0 sees 8 entities, agent 1 sees 2.
  const core::Observation obs = RandomObservation({8, 2}, 5);
  const auto [mean_all, v_all] = net->Forward(MakeBatch(obs));
  // Entities beyond the 5th do not matter...
  core::Observation changed = obs;
  for (int k = 5; k < 8; ++k) {
    for (int f = 0; f < core::kEntityFeatures; ++f) {
      changed.entities[(changed.entity_offset[0] + k) * core::kEntityFeatures + f] += 3.0f;
    }
  }
  const auto [mean_changed, v_changed] = net->Forward(MakeBatch(changed));
  EXPECT_LT((mean_all - mean_changed).abs().max().item<double>(), 1e-7);
  // ...but their order within the first five does (NNO is not permutation invariant).
  const auto [mean_perm, v_perm] = net->Forward(MakeBatch(Permuted(obs, 1)));
  EXPECT_GT((mean_all[1] - mean_perm[1]).abs().max().item<double>(), 1e-6);
  // Agent 1's three empty slots are zeros whatever else is in the batch.
  const auto [mean_alone, v_alone] = net->Forward(MakeBatch(obs, {1}));
  EXPECT_LT((mean_all[1] - mean_alone[0]).abs().max().item<double>(), 1e-6);
}


// The observation turned a quarter about the vertical: every (x, y) -> (-y, x).
core::Observation QuarterTurned(const core::Observation& in) {
  namespace ef = core::entity_feature;
  core::Observation out = in;
  auto turn = [](float* v) { const float x = v[0]; v[0] = -v[1]; v[1] = x; };
  for (int a = 0; a < out.num_agents; ++a) {
    for (int col : {0, 3, 6}) turn(out.ego.data() + a * core::kEgoFeatures + col);
  }
  for (std::size_t e = 0; e * core::kEntityFeatures < out.entities.size(); ++e) {
    for (int col : {ef::kRelativePosition, ef::kRelativeVelocity, ef::kAxis}) {
      turn(out.entities.data() + e * core::kEntityFeatures + col);
    }
  }
  return out;
}

// A canonical-frame net is equivariant under quarter turns: the world turned by 90 degrees
// gives the same value and the action turned by 90 degrees (exactly, the turns being
// permutations with sign changes), whatever the normaliser has seen. Cylinder axes along x,
// y and z (the structure's) check that a turned bar reads as the same bar.
TEST(CanonicalFrameTest, TheActionTurnsWithTheWorld) {
  namespace ef = core::entity_feature;
  for (EncoderKind kind : {EncoderKind::kDeepSet, EncoderKind::kNno}) {
    for (bool canonical : {true, false}) {
      torch::manual_seed(6);
      NetConfig c;
      c.encoder = kind;
      c.canonical_frame = canonical;
      PolicyNet net(c);
      torch::NoGradGuard no_grad;
      core::Observation obs = RandomObservation({6, 0, 3, 9, 1}, 8);
      for (std::size_t e = 0; e * core::kEntityFeatures < obs.entities.size(); ++e) {
        float* axis = obs.entities.data() + e * core::kEntityFeatures + ef::kAxis;
        std::fill(axis, axis + 3, 0.0f);
        axis[e % 3] = 1.0f;
      }
      net->UpdateNormalizer(MakeBatch(obs));
      const core::Observation turned = QuarterTurned(obs);
      const auto [mean, value] = net->Forward(MakeBatch(obs));
      const auto [mean_t, value_t] = net->Forward(MakeBatch(turned));
      const torch::Tensor expected = torch::stack({-mean.select(1, 1), mean.select(1, 0), mean.select(1, 2)}, 1);
      const double action_gap = (mean_t - expected).abs().max().item<double>();
      const double value_gap = (value_t - value).abs().max().item<double>();
      if (canonical) {
        EXPECT_LT(action_gap, 1e-6) << ToString(kind);
        EXPECT_LT(value_gap, 1e-6) << ToString(kind);
      } else {
        EXPECT_GT(action_gap, 1e-4) << ToString(kind) << ": a world-frame net should not be equivariant";
      }
    }
  }
}
// Without the flag, an empty NNO slot (zeros after normalisation) is the same input as an
// entity at the running mean; with it the two differ. A fresh net's statistics are mean 0,
// variance 1, so an all-zero entity is "at the mean".
TEST(NnoPresenceTest, AnEmptySlotIsNotAnEntityAtTheMean) {
  for (bool presence : {false, true}) {
    torch::manual_seed(6);
    NetConfig c;
    c.encoder = EncoderKind::kNno;
    c.nno_presence = presence;
    PolicyNet net(c);
    torch::NoGradGuard no_grad;
    const core::Observation empty = RandomObservation({0}, 3);
    core::Observation at_mean = empty;
    at_mean.entities.assign(core::kEntityFeatures, 0.0f);
    at_mean.entity_offset.back() = 1;
    const auto [mean_e, value_e] = net->Forward(MakeBatch(empty));
    const auto [mean_m, value_m] = net->Forward(MakeBatch(at_mean));
    const double gap = (mean_e - mean_m).abs().max().item<double>() + (value_e - value_m).abs().max().item<double>();
    if (presence) {
      EXPECT_GT(gap, 1e-5);
    } else {
      EXPECT_EQ(gap, 0.0);
    }
  }
}

TEST(GaeTest, MatchesAHandComputedExample) {
  // One agent, three steps, terminal at the last; gamma 0.9, lambda 0.5.
  const std::vector<float> r = {1.0f, 0.0f, 2.0f}, v = {0.5f, 1.0f, 1.5f};
  const std::vector<std::uint8_t> done = {0, 0, 1};
  const std::vector<int> next = {1, 2, -1};
  std::vector<float> adv, ret;
  ComputeGae(r, v, done, next, 0.9, 0.5, &adv, &ret);
  // delta2 = 2 - 1.5 = 0.5; delta1 = 0 + 0.9*1.5 - 1 = 0.35; delta0 = 1 + 0.9*1 - 0.5 = 1.4
  // A2 = 0.5; A1 = 0.35 + 0.45*0.5 = 0.575; A0 = 1.4 + 0.45*0.575 = 1.65875
  EXPECT_NEAR(adv[2], 0.5, 1e-6);
  EXPECT_NEAR(adv[1], 0.575, 1e-6);
  EXPECT_NEAR(adv[0], 1.65875, 1e-6);
  EXPECT_NEAR(ret[0], 1.65875 + 0.5, 1e-6);
}

TEST(GaeTest, InterleavedAgentsStaySeparate) {
  // Samples of agents A (0, 2) and B (1, 3) interleaved in time order.
  const std::vector<float> r = {1, 10, 1, 10}, v = {0, 0, 0, 0};
  const std::vector<std::uint8_t> done = {0, 0, 1, 1};
  const std::vector<int> next = {2, 3, -1, -1};
  std::vector<float> adv, ret;
  ComputeGae(r, v, done, next, 1.0, 1.0, &adv, &ret);
  EXPECT_NEAR(adv[0], 2.0, 1e-6);
  EXPECT_NEAR(adv[1], 20.0, 1e-6);
}

TEST(PpoLossTest, ClippedObjectiveOnATinyBatch) {
  const torch::Tensor log_std = torch::zeros({3});
  const torch::Tensor logp_old = torch::zeros({2});
  // Ratios e^0.5 = 1.65 with advantage +1: min(1.65, 1.2) = 1.2 (clipped); e^-0.5 = 0.61 with
  // advantage -1: min(-0.61, -0.8) = -0.8 (clipped, the more pessimistic term).
  const torch::Tensor logp = torch::tensor({0.5f, -0.5f});
  const torch::Tensor adv = torch::tensor({1.0f, -1.0f});
  const torch::Tensor value = torch::tensor({1.0f, 2.0f});
  const torch::Tensor ret = torch::tensor({0.0f, 2.0f});
  const PpoLoss l = ComputePpoLoss(logp, logp_old, adv, value, ret, log_std, 0.2, 0.5, 0.01);
  const double expected_policy = -(1.2 * 1.0 + 0.8 * -1.0) / 2.0;
  EXPECT_NEAR(l.policy.item<double>(), expected_policy, 1e-6);
  EXPECT_NEAR(l.value.item<double>(), 0.5, 1e-6);
  const double entropy = 3 * 0.5 * std::log(2 * M_PI * M_E);
  EXPECT_NEAR(l.entropy.item<double>(), entropy, 1e-5);
  EXPECT_NEAR(l.total.item<double>(), expected_policy + 0.25 - 0.01 * entropy, 1e-5);
  EXPECT_NEAR(l.clip_fraction.item<double>(), 1.0, 1e-6);
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = core::testing::MakeTempDir(
        std::string("learning_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

using PolicyFileTest = TempDir;

TEST_F(PolicyFileTest, SaveLoadRoundTripGivesIdenticalActions) {
  // DeepSet in both frames; NNO with and without the presence flag.
  const std::vector<std::pair<EncoderKind, bool>> cases = {
      {EncoderKind::kDeepSet, false}, {EncoderKind::kDeepSet, true}, {EncoderKind::kNno, false}, {EncoderKind::kNno, true}};
  for (const auto& [kind, flag] : cases) {
    const bool canonical = kind == EncoderKind::kDeepSet && flag;
    const bool presence = kind == EncoderKind::kNno && flag;
    torch::manual_seed(6);
    NetConfig c;
    c.encoder = kind;
    c.canonical_frame = canonical;
    c.nno_presence = presence;
    PolicyNet net{c};
    const core::Observation obs = RandomObservation({4, 9, 0}, 7);
    net->UpdateNormalizer(MakeBatch(obs));
    SavePolicy(net, Path("p.pt"));
    PolicyNet loaded = LoadPolicy(Path("p.pt"), &kind);
    EXPECT_EQ(loaded->config().canonical_frame, canonical);
    EXPECT_EQ(loaded->config().nno_presence, presence);
    torch::NoGradGuard no_grad;
    const auto a = net->Forward(MakeBatch(obs)).first;
    const auto b = loaded->Forward(MakeBatch(obs)).first;
    EXPECT_TRUE(torch::equal(a, b));
  }
}

TEST_F(PolicyFileTest, WrongKindMissingAndGarbageFilesAreRefused) {
  torch::manual_seed(6);
  NetConfig c;
  c.encoder = EncoderKind::kNno;
  PolicyNet nno(c);
  SavePolicy(nno, Path("nno.pt"));
  try {
    MakeLearnedController("dream:" + Path("nno.pt"));
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("is a nno policy, not a dream policy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeLearnedController("dream:" + Path("missing.pt")), io::ConfigError);
  std::ofstream(Path("garbage.pt")) << "not a policy";
  EXPECT_THROW(MakeLearnedController("nno:" + Path("garbage.pt")), io::ConfigError);
  EXPECT_EQ(MakeLearnedController("potential"), nullptr);
}

// Hostile policy files (class: bad architecture records, tensor shapes and values, corrupt
// containers): each is refused with a ConfigError naming the file and the field, before any
// allocation the record asks for.
void ExpectRefused(const std::string& path, const std::string& field) {
  try {
    LoadPolicy(path, nullptr);
    ADD_FAILURE() << path << " loaded";
  } catch (const io::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST_F(PolicyFileTest, HostileArchitectureRecordsAreRefusedBeforeAllocation) {
  struct Case { int index; std::int64_t value; const char* field; };
  const Case cases[] = {{5, 0, "embedding"}, {5, -5, "embedding"}, {5, 4'000'000'000'000, "embedding"},
                        {3, 0, "hidden1"},  {4, 1 << 20, "hidden2"}, {6, 0, "nno_k"},
                        {1, 7, "encoder"},  {2, -1, "pooling"},     {0, 2, "version"}};
  int k = 0;
  for (const Case& c : cases) {
    torch::manual_seed(1);
    PolicyNet net{NetConfig{}};
    for (auto& b : net->named_buffers()) {
      if (b.key() == "arch") b.value()[c.index].fill_(c.value);
    }
    const std::string path = Path("arch" + std::to_string(k++) + ".pt");
    SavePolicy(net, path);
    ExpectRefused(path, c.field);
  }
}

TEST_F(PolicyFileTest, HostileTensorsAreRefused) {
  auto save_with = [&](const std::string& name, const std::function<void(PolicyNet&)>& edit) {
    torch::manual_seed(1);
    PolicyNet net{NetConfig{}};
    edit(net);
    SavePolicy(net, Path(name));
    return Path(name);
  };
  auto buffer = [](PolicyNet& net, const std::string& key) {
    for (auto& b : net->named_buffers()) if (b.key() == key) return b.value();
    for (auto& b : net->named_parameters()) if (b.key() == key) return b.value();
    throw std::runtime_error("no tensor " + key);
  };
  torch::NoGradGuard no_grad;
  ExpectRefused(save_with("nan.pt", [&](PolicyNet& n) { buffer(n, "actor.0.weight")[0][0] = NAN; }),
                "actor.0.weight: holds NaN");
  ExpectRefused(save_with("var.pt", [&](PolicyNet& n) { buffer(n, "ego_var")[2] = -1.0; }), "ego_var");
  ExpectRefused(save_with("inf.pt", [&](PolicyNet& n) { buffer(n, "log_std")[1] = INFINITY; }), "log_std");
  // A tensor of the wrong shape: the record says embedding 10, phi's last layer has 12 rows.
  ExpectRefused(save_with("shape.pt", [&](PolicyNet& n) {
                  torch::Tensor w = buffer(n, "phi.4.weight");
                  w.set_(torch::zeros({12, w.size(1)}));
                }),
                "phi.4.weight: shape");
  // One flipped byte inside a stored weight: the zip CRC-32 says so.
  const std::string good = save_with("good.pt", [](PolicyNet&) {});
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  bytes[bytes.size() / 2] ^= 0x01;
  std::ofstream(Path("crc.pt"), std::ios::binary) << bytes;
  ExpectRefused(Path("crc.pt"), "CRC-32");
  std::ofstream(Path("short.pt"), std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  ExpectRefused(Path("short.pt"), "zip container");
  EXPECT_NO_THROW(LoadPolicy(good, nullptr));
  EXPECT_NO_THROW(LoadPolicy("data/policies/dream.pt", nullptr));
  EXPECT_NO_THROW(LoadPolicy("data/policies/nno.pt", nullptr));
}

// A trivial scenario: one UAV, no NCEs, 4 s episodes, no collision or boundary penalty, so
// the reward is the time penalty plus the progress bonus: a policy that learns to head for
// the destination gains up to 1 per step.
std::string TrivialScenario(const fs::path& dir) {
  const auto path = dir / "trivial.yaml";
  std::ofstream(path) << "name: trivial\nvertiport: " << fs::absolute("data/vertiport.yaml").string()
                      << "\nhorizon_steps: 40\nuav: {count: 1}\nnce: {count: 0}\n"
                      << "reward: {boundary: 0, collision: 0}\n";
  return path.string();
}

TrainConfig SmallConfig() {
  TrainConfig c;
  c.episodes_per_iteration = 8;
  c.epochs = 2;
  c.minibatch = 128;
  c.hidden1 = 32;
  c.hidden2 = 32;
  c.threads = 1;
  c.learning_rate = 1e-3;
  return c;
}

using TrainingTest = TempDir;

// A request for one PPO iteration on `scenario` into `out` (seed 5): a run with one checkpoint.
TrainRequest OneIterationRequest(const std::string& scenario, const std::string& out) {
  TrainRequest r;
  r.scenario = scenario;
  r.env_steps = 1;
  r.seed = 5;
  r.out_dir = out;
  r.progress = false;
  return r;
}

std::string ReadBytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(TrainingTest, ResumeGivesTheSameResultAsAnUninterruptedRun) {
  const std::string scenario = TrivialScenario(dir_);
  TrainRequest first;
  first.scenario = scenario;
  first.env_steps = 1;  // exactly one iteration
  first.seed = 5;
  first.out_dir = Path("interrupted");
  first.progress = false;
  const TrainOutcome one = Train(SmallConfig(), first);
  ASSERT_EQ(one.iterations, 1);
  TrainRequest second = first;
  second.env_steps = one.env_steps + 1;  // one more iteration
  second.resume = true;
  const TrainOutcome resumed = Train(SmallConfig(), second);
  EXPECT_EQ(resumed.iterations, 2);

  TrainRequest straight = first;
  straight.env_steps = one.env_steps + 1;
  straight.out_dir = Path("straight");
  const TrainOutcome uninterrupted = Train(SmallConfig(), straight);
  ASSERT_EQ(uninterrupted.iterations, 2);
  EXPECT_EQ(uninterrupted.env_steps, resumed.env_steps);
  PolicyNet a = LoadPolicy(resumed.policy_path, nullptr);
  PolicyNet b = LoadPolicy(uninterrupted.policy_path, nullptr);
  auto pa = a->parameters(), pb = b->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "parameter " << i;
  // The learning curve of the resumed run holds both iterations.
  std::ifstream curve(Path("interrupted") + "/learning_curve.csv");
  int lines = 0;
  for (std::string line; std::getline(curve, line);) ++lines;
  EXPECT_EQ(lines, 3);
}

TEST_F(TrainingTest, ResumeDuringTheCriticWarmUpGivesTheSameResult) {
  // Both optimisers' states cross the checkpoint: the critic's (stepped in the warm-up
  // iterations) and the full one's (stepped after them).
  TrainConfig config = SmallConfig();
  config.critic_warmup_iterations = 2;
  const std::string scenario = TrivialScenario(dir_);
  TrainRequest first;
  first.scenario = scenario;
  first.env_steps = 1;
  first.seed = 7;
  first.out_dir = Path("interrupted");
  first.progress = false;
  const TrainOutcome one = Train(config, first);
  ASSERT_EQ(one.iterations, 1);
  TrainRequest second = first;
  second.env_steps = 3 * one.env_steps;  // two more iterations of equal length (one world, fixed episodes)
  second.resume = true;
  const TrainOutcome resumed = Train(config, second);
  TrainRequest straight = second;
  straight.resume = false;
  straight.out_dir = Path("straight");
  const TrainOutcome uninterrupted = Train(config, straight);
  ASSERT_EQ(resumed.iterations, uninterrupted.iterations);
  ASSERT_GE(resumed.iterations, 2);
  EXPECT_EQ(ReadBytesOf(resumed.policy_path), ReadBytesOf(uninterrupted.policy_path));
}

// Class: checkpointing under a kill at any instruction and corrupt checkpoints. The states a
// kill can leave (a half-written staging directory, a complete directory the manifest does not
// name yet) must resume from the manifest's checkpoint; a corrupt one is refused.
TEST_F(TrainingTest, ResumeUsesTheManifestsCheckpointAndRefusesCorruptOnes) {
  const std::string scenario = TrivialScenario(dir_);
  const TrainRequest first = OneIterationRequest(scenario, Path("run"));
  const TrainOutcome one = Train(SmallConfig(), first);
  ASSERT_EQ(one.iterations, 1);
  const fs::path run = Path("run");
  ASSERT_TRUE(fs::exists(run / "checkpoint.json"));
  ASSERT_TRUE(fs::exists(run / "checkpoints" / "00000001" / "model.pt"));
  // Debris of a killed save of iteration 2: a partial staging directory and a complete but
  // unnamed one (killed before the manifest's rename).
  fs::create_directories(run / "checkpoints" / "00000002.tmp.999");
  std::ofstream(run / "checkpoints" / "00000002.tmp.999" / "model.pt") << "half";
  fs::copy(run / "checkpoints" / "00000001", run / "checkpoints" / "00000002");
  fs::copy(run, Path("copy"), fs::copy_options::recursive);

  TrainRequest resume = first;
  resume.env_steps = one.env_steps + 1;  // exactly one more iteration
  resume.resume = true;
  EXPECT_EQ(Train(SmallConfig(), resume).iterations, 2);
  EXPECT_FALSE(fs::exists(run / "checkpoints" / "00000002.tmp.999"));
  EXPECT_FALSE(fs::exists(run / "checkpoints" / "00000001"));  // superseded, removed after the manifest

  // A fresh run refuses a directory with another run's files unless told to replace them.
  TrainRequest again = first;
  again.out_dir = Path("copy");
  EXPECT_THROW(Train(SmallConfig(), again), io::ConfigError);

  // One flipped byte in the checkpoint the manifest names.
  const fs::path model = fs::path(Path("copy")) / "checkpoints" / "00000001" / "model.pt";
  std::string bytes;
  {
    std::ifstream in(model, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  bytes[bytes.size() / 2] ^= 0x10;
  std::ofstream(model, std::ios::binary | std::ios::trunc) << bytes;
  TrainRequest corrupt = resume;
  corrupt.out_dir = Path("copy");
  try {
    Train(SmallConfig(), corrupt);
    ADD_FAILURE() << "corrupt checkpoint accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("CRC-32"), std::string::npos) << e.what();
  }
}

// Class: crafted checkpoints. The manifest's sizes and CRC-32s match (an attacker or a bug can
// write both), so only the readers behind it stand between the bytes and an allocation:
// model.pt goes through the policy-file reader (architecture range-checked and compared with
// the training config, every tensor's shape checked before anything is allocated), the Adam
// states through the same archive reader with every shape, step and moment checked. Each is
// refused with one ConfigError line naming the file and the tensor or field.
std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The optimiser state file `bytes` with `edit` applied to its tensors (rewritten as a module of
// buffers, the format the trainer writes).
std::string EditedArchive(const std::string& bytes,
                          const std::function<void(std::map<std::string, torch::Tensor>*)>& edit) {
  const fs::path tmp = core::testing::MakeTempDir("archive") / "in.pt";
  std::ofstream(tmp, std::ios::binary) << bytes;
  std::map<std::string, torch::Tensor> tensors;
  for (const auto& [name, t] : ReadPolicyTensors(tmp.string())) {
    const auto type = t.type == StoredType::kFloat32   ? torch::kFloat32
                      : t.type == StoredType::kFloat64 ? torch::kFloat64
                                                       : torch::kInt64;
    torch::Tensor x = torch::empty(t.sizes, type);
    std::memcpy(x.data_ptr(), t.bytes.data(), t.bytes.size());
    tensors[name] = x;
  }
  fs::remove_all(tmp.parent_path());
  edit(&tensors);
  auto m = std::make_shared<torch::nn::Module>();
  for (const auto& [name, t] : tensors) m->register_buffer(name, t);
  std::ostringstream out;
  torch::save(m, out);
  return out.str();
}

TEST_F(TrainingTest, CraftedCheckpointsWithMatchingManifestsAreRefused) {
  const std::string scenario = TrivialScenario(dir_);
  const TrainRequest first = OneIterationRequest(scenario, Path("run"));
  const TrainOutcome one = Train(SmallConfig(), first);
  ASSERT_EQ(one.iterations, 1);
  const fs::path checkpoint = fs::path(Path("run")) / "checkpoints" / "00000001";
  const std::string optimizer = ReadBytes(checkpoint / "optimizer.pt");
  const std::string critic = ReadBytes(checkpoint / "critic_optimizer.pt");
  int k = 0;
  // Copies the run, puts `bytes` in as `file` with a matching manifest entry, resumes, and
  // expects a ConfigError "<that file>: ...<field>...".
  auto expect_refused = [&](const std::string& file, const std::string& bytes, const std::string& field) {
    const fs::path run = Path("crafted" + std::to_string(k++));
    fs::copy(Path("run"), run, fs::copy_options::recursive);
    const fs::path target = run / "checkpoints" / "00000001" / file;
    std::ofstream(target, std::ios::binary | std::ios::trunc) << bytes;
    nlohmann::json manifest = nlohmann::json::parse(ReadBytes(run / "checkpoint.json"));
    manifest["files"][file] = {{"bytes", bytes.size()}, {"crc32", io::Crc32(bytes)}};
    std::ofstream(run / "checkpoint.json", std::ios::trunc) << manifest.dump(2) << "\n";
    TrainRequest resume = first;
    resume.out_dir = run.string();
    resume.env_steps = one.env_steps + 1;
    resume.resume = true;
    try {
      Train(SmallConfig(), resume);
      ADD_FAILURE() << field << ": crafted " << file << " accepted";
    } catch (const io::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(target.string() + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  auto net_file = [](const std::function<void(NetConfig*)>& arch, const std::function<void(PolicyNet&)>& edit) {
    NetConfig c;
    c.hidden1 = c.hidden2 = 32;  // SmallConfig's
    arch(&c);
    torch::manual_seed(1);
    PolicyNet net(c);
    torch::NoGradGuard no_grad;
    edit(net);
    return SerializePolicy(net);
  };
  auto none = [](PolicyNet&) {};
  auto same = [](NetConfig*) {};
  // model.pt of another architecture, and one whose record asks for 4e12-wide layers.
  expect_refused("model.pt", net_file([](NetConfig* c) { c->hidden1 = 64; }, none),
                 "architecture.hidden1: value 64 differs from the training config's 32");
  expect_refused("model.pt", net_file([](NetConfig* c) { c->encoder = EncoderKind::kNno; }, none), "is a nno policy");
  expect_refused("model.pt", net_file(same, [](PolicyNet& n) {
                   for (auto& b : n->named_buffers()) if (b.key() == "arch") b.value()[5].fill_(4'000'000'000'000);
                 }), "architecture.embedding: value 4000000000000");
  expect_refused("model.pt", net_file(same, [](PolicyNet& n) {
                   for (auto& p : n->named_parameters()) if (p.key() == "critic.2.weight") p.value()[0][0] = NAN;
                 }), "critic.2.weight: holds NaN");
  // The fuzzer's input that made LibTorch's unpickler allocate 22 GB, as model.pt and as
  // an optimiser state.
  const std::string fuzz = ReadBytes("tests/fuzz/corpus/fuzz_policy/regression-b428ee7d.pt");
  ASSERT_FALSE(fuzz.empty());
  expect_refused("model.pt", fuzz, "memo index 1389819799");
  expect_refused("optimizer.pt", fuzz, "memo index 1389819799");
  // Adam states: NaN or negative moments, a wrong or huge shape, a step of 0, a stray tensor.
  auto edited = [&](const std::string& bytes, const std::function<void(std::map<std::string, torch::Tensor>*)>& edit) {
    return EditedArchive(bytes, edit);
  };
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->at("exp_avg_sq_0").view(-1)[0] = NAN; }),
                 "exp_avg_sq_0: holds NaN");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->at("exp_avg_2").view(-1)[0] = INFINITY; }),
                 "exp_avg_2: holds NaN or infinite");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->at("exp_avg_sq_5").view(-1)[0] = -1.0f; }),
                 "exp_avg_sq_5: holds negative values");
  // The critic's optimiser has taken no step yet (no warm-up iterations): a state of one
  // parameter without its moments.
  expect_refused("critic_optimizer.pt", edited(critic, [](auto* t) { (*t)["step_1"] = torch::ones({1}, torch::kInt64); }),
                 "step_1: parameter 1's state is incomplete");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { (*t)["exp_avg_1"] = torch::zeros({7}); }),
                 "exp_avg_1: shape [7] of Float, expected");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { (*t)["exp_avg_1"] = torch::zeros({1 << 22}); }),
                 "exp_avg_1: shape [4194304]");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->at("step_0").fill_(0); }),
                 "step_0: value 0 must be in [1, 2^53]");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->erase("exp_avg_sq_4"); }),
                 "step_4: parameter 4's state is incomplete");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { (*t)["stray"] = torch::zeros({2}); }),
                 "stray: not a tensor of this optimiser's state");
  expect_refused("optimizer.pt", edited(optimizer, [](auto* t) { t->at("format")[1] = 3; }),
                 "format: value 3 parameters");
  expect_refused("critic_optimizer.pt", edited(critic, [](auto* t) { t->at("options")[2] = 1.0; }),
                 "options: beta2 value 1 must be in [0, 1)");
  // The optimiser file of the previous format (LibTorch's own serialisation) is not unpickled.
  {
    torch::manual_seed(1);
    PolicyNet net{NetConfig{}};
    torch::optim::Adam adam(net->parameters());
    std::ostringstream old;
    torch::save(adam, old);
    expect_refused("optimizer.pt", old.str(), "data.pkl: opcode");
  }
  // Control: the untouched copy resumes.
  fs::copy(Path("run"), Path("control"), fs::copy_options::recursive);
  TrainRequest control = first;
  control.out_dir = Path("control");
  control.env_steps = one.env_steps + 1;
  control.resume = true;
  EXPECT_EQ(Train(SmallConfig(), control).iterations, 2);
}

TEST_F(TrainingTest, ShortTrainingOnATrivialScenarioImprovesReward) {
  // Statistical: over three seeds, the mean episode reward of the last five iterations beats
  // the first three in at least two.
  const std::string scenario = TrivialScenario(dir_);
  int improved = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    TrainRequest r;
    r.scenario = scenario;
    r.env_steps = 25 * 8 * 40;
    r.seed = seed;
    r.out_dir = Path("seed" + std::to_string(seed));
    r.progress = false;
    Train(SmallConfig(), r);
    std::ifstream in(r.out_dir + "/learning_curve.csv");
    std::string line;
    std::getline(in, line);
    std::vector<double> rewards;
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string cell;
      for (int k = 0; k < 3; ++k) std::getline(ss, cell, ',');
      rewards.push_back(std::stod(cell));
    }
    ASSERT_GE(rewards.size(), 10u);
    const double first = (rewards[0] + rewards[1] + rewards[2]) / 3.0;
    const std::size_t n = rewards.size();
    double last = 0.0;
    for (std::size_t k = n - 5; k < n; ++k) last += rewards[k] / 5.0;
    improved += last > first;
  }
  EXPECT_GE(improved, 2);
}

// A curriculum that starts at 0.5 m, doubles after every iteration (a success bar of 0) and
// ends past 1.5 m: 0.5, 1.0, then the scenario's missions.
TrainConfig QuickCurriculumConfig() {
  TrainConfig c = SmallConfig();
  c.curriculum_radius = 0.5;
  c.curriculum_growth = 2.0;
  c.curriculum_success = 0.0;
  c.curriculum_full_radius = 1.5;
  return c;
}

// The curriculum's radius as the curve logs it: 0.5 m, doubled after each iteration that
// reaches the success bar (0 here: every one), then the scenario's own missions (0) once it
// passes the full radius.
TEST_F(TrainingTest, TheCurriculumRadiusGrowsThenGivesWayToTheScenariosMissions) {
  TrainConfig c = QuickCurriculumConfig();
  TrainRequest r = OneIterationRequest(TrivialScenario(dir_), Path("curriculum"));
  r.env_steps = 4 * 8 * 40;  // an iteration flies 8 episodes of 40 steps at most: >= 4 iterations
  ASSERT_GE(Train(c, r).iterations, 4);
  std::ifstream in(Path("curriculum") + "/learning_curve.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> columns;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) columns.push_back(line);
  const auto at = std::find(columns.begin(), columns.end(), "start_radius") - columns.begin();
  ASSERT_LT(at, static_cast<long>(columns.size()));
  std::vector<double> radius;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) cells.push_back(line);
    radius.push_back(std::stod(cells[at]));
  }
  ASSERT_GE(radius.size(), 4u);
  EXPECT_EQ(std::vector<double>(radius.begin(), radius.begin() + 4), (std::vector<double>{0.5, 1.0, 0.0, 0.0}));
}

// curriculum_keep changes the rollouts only once the curriculum is over: with every episode
// kept near its destination the curve equals the run without it up to the last curriculum
// iteration, then its episodes (shorter or longer, never the same) depart from it.
TEST_F(TrainingTest, CurriculumKeepActsOnlyAfterTheCurriculum) {
  TrainConfig c = QuickCurriculumConfig();
  auto env_steps = [&](double keep, const std::string& name) {
    c.curriculum_keep = keep;
    TrainRequest r = OneIterationRequest(TrivialScenario(dir_), Path(name));
    r.env_steps = 6 * 8 * 40;
    Train(c, r);
    std::ifstream in(Path(name) + "/learning_curve.csv");
    std::string line;
    std::getline(in, line);
    std::vector<long> steps;
    while (std::getline(in, line)) steps.push_back(std::stol(line.substr(0, line.find(','))));
    return steps;
  };
  const std::vector<long> off = env_steps(0.0, "keep_off"), on = env_steps(1.0, "keep_on");
  ASSERT_GE(std::min(off.size(), on.size()), 4u);
  EXPECT_EQ(std::vector<long>(off.begin(), off.begin() + 2), std::vector<long>(on.begin(), on.begin() + 2));
  EXPECT_NE(std::vector<long>(off.begin(), off.begin() + 4), std::vector<long>(on.begin(), on.begin() + 4));
}

TEST_F(TrainingTest, DrawnWorldsTheVertiportCannotHoldAreRefusedBeforeTraining) {
  TrainConfig c = SmallConfig();
  c.uavs_min = 4;
  c.uavs_max = 9;  // the vertiport has 8 pads
  try {
    Train(c, OneIterationRequest(TrivialScenario(dir_), Path("too_many")));
    ADD_FAILURE() << "9 UAVs accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("uavs_max/nces_max: scenario 'trivial': uav.count: value 9"),
              std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(Path("too_many") + "/learning_curve.csv"));
}

TEST_F(TrainingTest, BehaviourCloningFitsTheDemonstrations) {
  // Demonstrations of a known linear rule a = -0.5 * (ego[0..2]) clipped; BC must fit it.
  core::Demonstrations d;
  d.obs = RandomObservation(std::vector<int>(600, 3), 11);
  for (int a = 0; a < d.obs.num_agents; ++a) {
    d.records.push_back({});
    for (int k = 0; k < 3; ++k) d.actions.push_back(0.25f * d.obs.ego_of(a)[k]);
  }
  core::WriteDemonstrations(Path("demos.bin"), d);
  const DemoSet set = LoadDemoSet(Path("demos.bin"), 1e9);
  ASSERT_EQ(set.size(), 600u);
  torch::manual_seed(8);
  PolicyNet net{NetConfig{}};
  TrainConfig c = SmallConfig();
  c.bc_epochs = 60;
  c.bc_minibatch = 64;
  core::Rng rng(1);
  const BcReport report = BehaviourClone(net, set, c, &rng);
  EXPECT_LT(report.last_loss, 0.1 * report.first_loss);
}

TEST(TrainConfigTest, BadValuesAreRefusedWithFieldAndValue) {
  const auto path = fs::temp_directory_path() / ("vp_bad_train." + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "gamma: 1.5\n";
  EXPECT_THROW(LoadTrainConfig(path.string()), io::ConfigError);
  std::ofstream(path) << "minibach: 64\n";
  try {
    LoadTrainConfig(path.string());
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("minibach: unknown field"), std::string::npos);
  }
  // The curriculum and the drawn worlds: rules across keys name the first key.
  for (const auto& [text, message] : std::vector<std::pair<std::string, std::string>>{
           {"curriculum_radius: 0.5\ncurriculum_growth: 1\n", "curriculum_growth: value 1"},
           {"curriculum_success: 1.5\n", "curriculum_success: value '1.5' must be in [0, 1]"},
           {"uavs_min: 9\nuavs_max: 8\n", "uavs_min: value 9 must be in [1, uavs_max 8]"},
           {"nces_min: -1\nnces_max: 16\n", "nces_min: value -1 must be in [0, nces_max 16]"},
           {"entropy_final_fraction: 2\n", "entropy_final_fraction: value '2' must be in [0, 1]"},
           {"schedule_steps: -5\n", "schedule_steps: value '-5' must be >= 0"},
           {"nno_presence: true\n", "nno_presence: value true needs algo nno"},
           {"max_grad_norm: 1e39\n", "max_grad_norm: value '1e39' must be > 0 and a float's range"}}) {
    std::ofstream(path) << text;
    try {
      LoadTrainConfig(path.string());
      ADD_FAILURE() << text;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  fs::remove(path);
}

}  // namespace
}  // namespace vp::learning
