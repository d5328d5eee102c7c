// EnvPool-style determinism: the same seed gives identical bytes, another seed differs, and
// episode i is the same initial condition and NCE path whatever controller flies it.

#include "core/runner.h"
#include "core/trajectory_recorder.h"
#include "core/vector_env.h"
#include "planners/reactive.h"
#include "test_world.h"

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

TEST(DeterminismTest, VectorEnvStartsTheSameEpisodesAsSingleRunsAndAutoResets) {
  const Model model = testing::PaperModel();
  VectorEnv venv(model, 21, 3);
  for (int e = 0; e < 3; ++e) {
    EpisodeState single;
    ResetEpisode(model, 21, e, &single);
    for (std::size_t i = 0; i < single.uavs.size(); ++i) {
      EXPECT_EQ(venv.state(e).uavs[i].p, single.uavs[i].p);
    }
  }
  // After enough steps every env has been reset at least once onto episode e + 3.
  for (int k = 0; k < 501; ++k) venv.Step();
  for (int e = 0; e < 3; ++e) EXPECT_EQ(venv.state(e).episode % 3, e);
  EXPECT_GE(venv.episodes_done(), 3);
}

TEST(DeterminismTest, RecordedTrajectoriesAreByteIdentical) {
  const Model model = testing::PaperModel();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("vp_det_test." + std::to_string(::getpid()));  // parallel ctest runs
  std::filesystem::remove_all(dir);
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
