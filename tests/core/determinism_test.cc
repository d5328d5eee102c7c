// EnvPool-style determinism: the same seed gives identical bytes, another seed differs, and
// episode i is the same initial condition and NCE path whatever controller flies it.

#include "core/runner.h"
#include "core/trajectory_recorder.h"
#include "core/vector_env.h"
#include "planners/reactive.h"
#include "test_world.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vp::core {
namespace {

// Appends the raw bytes of every double of the state (positions, velocities, NCEs).
class StateHasher : public StepObserver {
 public:
  void OnStep(const Model&, const EpisodeState& before, const std::vector<Vec3>&,
              const StepResult& r, const EpisodeState&) override {
    for (const UavState& u : before.uavs) Add(u.p), Add(u.v);
    for (const NceState& n : before.nces) Add(n.p);
    for (double x : r.rewards) bytes.append(reinterpret_cast<const char*>(&x), sizeof x);
  }
  void Add(const Vec3& v) { bytes.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double)); }
  std::string bytes;
};

// Records, per episode, the initial UAV state and the NCE trajectory.
class InitialAndNces : public StepObserver {
 public:
  void BeginEpisode(const Model&, const EpisodeState& s) override {
    initial.emplace_back();
    nces.emplace_back();
    for (const UavState& u : s.uavs) {
      Add(&initial.back(), u.p), Add(&initial.back(), u.mission.destination);
      initial.back().push_back(static_cast<char>(u.mission.type));
    }
  }
  void OnStep(const Model&, const EpisodeState& before, const std::vector<Vec3>&,
              const StepResult&, const EpisodeState&) override {
    nces.back().emplace_back();
    for (const NceState& n : before.nces) Add(&nces.back().back(), n.p);
  }
  static void Add(std::string* out, const Vec3& v) {
    out->append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double));
  }
  std::vector<std::string> initial;
  std::vector<std::vector<std::string>> nces;  // [episode][step]
};

std::string RunHash(std::uint64_t seed, Controller* controller) {
  const Model model = testing::PaperModel();
  StateHasher h;
  RunOptions o;
  o.episodes = 3;
  o.seed = seed;
  RunEpisodes(model, controller, o, &h);
  return h.bytes;
}

TEST(DeterminismTest, SameSeedSameBytesOtherSeedDiffers) {
  planners::PotentialController a, b, c;
  const std::string h1 = RunHash(11, &a);
  const std::string h2 = RunHash(11, &b);
  const std::string h3 = RunHash(12, &c);
  ASSERT_FALSE(h1.empty());
  EXPECT_TRUE(h1 == h2);
  EXPECT_FALSE(h1 == h3);
}

TEST(DeterminismTest, EpisodeIsIndependentOfTheController) {
  const Model model = testing::PaperModel();
  planners::StraightController straight;
  planners::PotentialController potential;
  RunOptions o;
  o.episodes = 4;
  o.seed = 5;
  InitialAndNces hs, hp;
  RunEpisodes(model, &straight, o, &hs);
  RunEpisodes(model, &potential, o, &hp);
  ASSERT_EQ(hs.initial.size(), 4u);
  EXPECT_TRUE(hs.initial == hp.initial);
  // Straight episodes end early (collisions): compare NCE paths over the common prefix.
  for (std::size_t e = 0; e < 4; ++e) {
    const std::size_t n = std::min(hs.nces[e].size(), hp.nces[e].size());
    ASSERT_GE(n, 10u);
    for (std::size_t t = 0; t < n; ++t) ASSERT_TRUE(hs.nces[e][t] == hp.nces[e][t]) << e << " " << t;
  }
}

TEST(DeterminismTest, EpisodeDoesNotDependOnWhatRanBefore) {
  const Model model = testing::PaperModel();
  EpisodeState a, b;
  ResetEpisode(model, 9, 17, &a);
  ResetEpisode(model, 9, 3, &b);
  ResetEpisode(model, 9, 17, &b);
  for (std::size_t i = 0; i < a.uavs.size(); ++i) EXPECT_EQ(a.uavs[i].p, b.uavs[i].p);
  for (std::size_t k = 0; k < a.nces.size(); ++k) EXPECT_EQ(a.nces[k].p, b.nces[k].p);
}

// Every environment of a VectorEnv, stepped with the straight controller's commands, is in the
// same state after every step as a single episode stepped alone with the same commands, and
// after its auto-reset it is episode e + 3k, as if that episode had been reset alone.
void ExpectSameState(const EpisodeState& a, const EpisodeState& b, int e, int k) {
  ASSERT_EQ(a.episode, b.episode) << "env " << e << " step " << k;
  ASSERT_EQ(a.t, b.t) << "env " << e << " step " << k;
  ASSERT_EQ(a.done, b.done) << "env " << e << " step " << k;
  ASSERT_EQ(a.uavs.size(), b.uavs.size());
  for (std::size_t i = 0; i < a.uavs.size(); ++i) {
    ASSERT_EQ(a.uavs[i].p, b.uavs[i].p) << "env " << e << " step " << k << " uav " << i;
    ASSERT_EQ(a.uavs[i].v, b.uavs[i].v) << "env " << e << " step " << k << " uav " << i;
    ASSERT_EQ(a.uavs[i].status, b.uavs[i].status) << "env " << e << " step " << k << " uav " << i;
    ASSERT_EQ(a.uavs[i].episode_reward, b.uavs[i].episode_reward) << "env " << e << " uav " << i;
    ASSERT_EQ(a.uavs[i].mission.destination, b.uavs[i].mission.destination);
  }
  ASSERT_EQ(a.nces.size(), b.nces.size());
  for (std::size_t j = 0; j < a.nces.size(); ++j) {
    ASSERT_EQ(a.nces[j].p, b.nces[j].p) << "env " << e << " step " << k << " nce " << j;
  }
}

TEST(DeterminismTest, VectorEnvPlaysTheSameEpisodesAsSingleRunsAcrossAutoResets) {
  const Model model = testing::PaperModel();
  const int n = 3;
  VectorEnv venv(model, 21, n);
  planners::StraightController straight;
  std::vector<EpisodeState> single(n);
  for (int e = 0; e < n; ++e) {
    ResetEpisode(model, 21, e, &single[e]);
    ExpectSameState(venv.state(e), single[e], e, 0);
  }
  StepResult result;
  int resets = 0;
  for (int k = 1; k <= 600; ++k) {
    for (int e = 0; e < n; ++e) {
      std::vector<Vec3>& a = venv.actions()[e];
      for (Vec3& x : a) x.setZero();
      straight.Act(model, single[e], nullptr, &a);
    }
    const std::vector<std::vector<Vec3>> commands = venv.actions();
    venv.Step();
    for (int e = 0; e < n; ++e) {
      Step(model, commands[e], &single[e], &result);
      if (single[e].done) {  // the vector env has already moved on to its next episode
        ASSERT_TRUE(venv.result(e).done) << "env " << e << " step " << k;
        ResetEpisode(model, 21, single[e].episode + n, &single[e]);
        ++resets;
      }
      ExpectSameState(venv.state(e), single[e], e, k);
    }
  }
  EXPECT_GE(resets, n);  // every environment went through an auto-reset
  EXPECT_EQ(venv.episodes_done(), resets);
}

TEST(DeterminismTest, RecordedTrajectoriesAreByteIdentical) {
  const Model model = testing::PaperModel();
  const testing::ScopedTempDir temp("determinism");
  const auto& dir = temp.path();
  std::string contents[2];
  for (int run = 0; run < 2; ++run) {
    const auto d = dir / std::to_string(run);
    std::filesystem::create_directories(d);
    planners::PotentialController c;
    TrajectoryRecorder rec(d.string(), "paper", c.name());
    RunOptions o;
    o.episodes = 1;
    o.seed = 4;
    RunEpisodes(model, &c, o, &rec);
    std::ifstream in(d / TrajectoryRecorder::EpisodeFileName(0));
    std::stringstream ss;
    ss << in.rdbuf();
    contents[run] = ss.str();
  }
  EXPECT_GT(contents[0].size(), 1000u);
  EXPECT_TRUE(contents[0] == contents[1]);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vp::core
