// Demonstrations recorded from an OMPL expert: the observation stored for each step is the
// learned policies' observation (core::BuildObservation) at that step, the action is the one the
// simulator applied, only successful missions are kept, and the file survives a round trip.
// Corrupted files are rejected naming the file and the byte offset.

#include "core/demonstrations.h"
#include "base/config_reader.h"
#include "core/runner.h"
#include "planners/controller_factory.h"
#include "tests/core/test_world.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace vp::core {
namespace {

std::string TempPath(const std::string& name) {
  static const testing::ScopedTempDir dir("demos");  // this process's own, removed at exit
  return dir.File(name);
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Records, next to the recorder, each step's observation as BuildObservation makes it.
class ObservationLog : public StepObserver {
 public:
  explicit ObservationLog(DemonstrationRecorder* recorder) : recorder_(recorder) {}
  void BeginEpisode(const Model& m, const EpisodeState& s) override { recorder_->BeginEpisode(m, s); }
  void OnStep(const Model& m, const EpisodeState& before, const std::vector<Vec3>& actions,
              const StepResult& result, const EpisodeState& after) override {
    recorder_->OnStep(m, before, actions, result, after);
    Observation obs;
    BuildObservation(m, before, &obs);
    for (int a = 0; a < obs.num_agents; ++a) {
      const int uav = obs.agent_uav[a];
      Step s;
      s.episode = before.episode;
      s.uav = uav;
      s.t = before.t;
      s.ego.assign(obs.ego_of(a), obs.ego_of(a) + kEgoFeatures);
      s.entities.assign(obs.entity(a, 0), obs.entity(a, 0) + obs.num_entities(a) * kEntityFeatures);
      s.applied = result.applied[uav].cast<float>();
      steps.push_back(s);
    }
  }
  void EndEpisode(const Model& m, const EpisodeState& s) override {
    recorder_->EndEpisode(m, s);
    for (const UavState& u : s.uavs) final_status.push_back(u.status);
  }

  struct Step {
    std::int64_t episode;
    int uav, t;
    std::vector<float> ego, entities;
    Eigen::Vector3f applied;
  };
  std::vector<Step> steps;
  std::vector<UavStatus> final_status;  // per episode and UAV, in order

 private:
  DemonstrationRecorder* recorder_;
};

TEST(DemonstrationsTest, OmplExpertStepsRoundTripAsThePoliciesSeeThem) {
  const Model model = testing::PaperModel();
  // Iteration-capped RRT (budgets not binding): the steps logged do not depend on the machine.
  auto expert = planners::MakeClassicalController(
      "ompl:RRT,max_iterations=30000,time_budget_s=600,initial_time_budget_s=600", model);
  DemonstrationRecorder recorder;
  ObservationLog log(&recorder);
  RunOptions options;
  options.episodes = 2;
  options.seed = 4;
  RunEpisodes(model, expert.get(), options, &log);

  // Expected: every logged step of a mission that ended in success, in order.
  const int n = model.config().num_uavs;
  std::vector<const ObservationLog::Step*> expected;
  for (const auto& s : log.steps) {
    if (log.final_status[s.episode * n + s.uav] == UavStatus::kSuccess) expected.push_back(&s);
  }
  ASSERT_GT(expected.size(), 100u);

  const std::string path = TempPath("roundtrip.bin");
  WriteDemonstrations(path, recorder.demonstrations());
  const Demonstrations d = ReadDemonstrations(path);
  ASSERT_EQ(d.size(), expected.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    const ObservationLog::Step& e = *expected[k];
    ASSERT_EQ(d.records[k].episode, e.episode);
    ASSERT_EQ(d.records[k].uav, e.uav);
    ASSERT_EQ(d.records[k].step, e.t);
    const int a = static_cast<int>(k);
    ASSERT_EQ(std::vector<float>(d.obs.ego_of(a), d.obs.ego_of(a) + kEgoFeatures), e.ego) << k;
    ASSERT_EQ(d.obs.num_entities(a) * kEntityFeatures, static_cast<int>(e.entities.size())) << k;
    for (std::size_t f = 0; f < e.entities.size(); ++f) ASSERT_EQ(d.obs.entity(a, 0)[f], e.entities[f]);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(d.actions[3 * k + i], e.applied[i]);
  }
  std::remove(path.c_str());
}

TEST(DemonstrationsTest, CorruptedFilesAreRejectedWithFileAndOffset) {
  Demonstrations d;
  d.obs.Clear();
  const Model model = testing::PaperModel();
  EpisodeState s = testing::QuietState(model);
  AppendAgentObservation(model, s, 0, &d.obs);
  d.records.push_back(DemoRecord{});
  d.actions = {0.1f, 0.2f, 0.3f};
  const std::string path = TempPath("corrupt.bin");
  WriteDemonstrations(path, d);
  const std::string good = Bytes(path);
  ASSERT_NO_THROW(ReadDemonstrations(path));

  auto expect_rejected = [&](const std::string& bytes, const std::string& what) {
    WriteBytes(path, bytes);
    try {
      ReadDemonstrations(path);
      ADD_FAILURE() << what << ": accepted";
    } catch (const io::ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << what << ": " << msg;
      EXPECT_NE(msg.find("byte"), std::string::npos) << what << ": " << msg;
    }
  };
  std::string bad = good;
  bad[0] = 'X';
  expect_rejected(bad, "bad magic");
  bad = good;
  bad[8] = 9;  // version
  expect_rejected(bad, "bad version");
  bad = good;
  bad[12] = 10;  // ego feature count
  expect_rejected(bad, "feature size");
  expect_rejected(good.substr(0, good.size() - 5), "truncated");
  expect_rejected(good + "xx", "trailing bytes");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace vp::core
