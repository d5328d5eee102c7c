// The safety layer's interventions in the trajectory JSONL: a UAV step record carries a
// "safety" object exactly when the layer applied another command than the inner controller's
// (checked step by step against what the inner controller commanded, and in total against the
// layer's `modified` counter); recordings without the layer carry none and keep their bytes.

#include "core/runner.h"
#include "core/trajectory_recorder.h"
#include "planners/controller_factory.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"
#include "tests/core/test_world.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

namespace vp::safety {
namespace {

namespace fs = std::filesystem;
using Key = std::tuple<std::int64_t, std::int64_t, int>;  // episode, t, uav

// Passes the wrapped controller's commands through and keeps a copy of each active UAV's.
class CommandLog : public core::Controller {
 public:
  CommandLog(std::unique_ptr<core::Controller> inner, std::map<Key, Vec3>* log)
      : inner_(std::move(inner)), log_(log) {}
  std::string name() const override { return inner_->name(); }
  void BeginEpisode(const core::Model& model, const core::EpisodeState& state) override {
    inner_->BeginEpisode(model, state);
  }
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<Vec3>* actions) override {
    inner_->Act(model, state, observation, actions);
    for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
      if (state.uavs[i].active()) (*log_)[{state.episode, state.t, i}] = (*actions)[i];
    }
  }

 private:
  std::unique_ptr<core::Controller> inner_;
  std::map<Key, Vec3>* log_;
};

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path FreshDir(const std::string& name) {
  static const core::testing::ScopedTempDir root("interventions");  // removed at exit
  const fs::path dir = root.path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Records `episodes` episodes of seed 11 flown by `controller` into `dir`, with the recorder
// told about the controller.
void Record(const core::Model& model, core::Controller* controller, const fs::path& dir,
            int episodes, bool tell_recorder = true) {
  core::TrajectoryRecorder recorder(dir.string(), "paper", controller->name());
  if (tell_recorder) recorder.set_controller(controller);
  core::RunOptions options;
  options.episodes = episodes;
  options.seed = 11;
  core::RunEpisodes(model, controller, options, &recorder);
}

Vec3 ToVec(const nlohmann::json& v) { return Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); }

class RecordedInterventions : public ::testing::TestWithParam<const char*> {};

TEST_P(RecordedInterventions, AreMarkedExactlyWhereTheLayerChangedTheCommand) {
  const core::Model model = core::testing::PaperModel();
  const int episodes = 2;
  std::map<Key, Vec3> nominal;
  SafetyConfig config = *ParseSafetySpec(GetParam());
  config.ipopt.time_budget_ms = 1e4;  // no wall-clock budget: the run is deterministic
  SafetyLayer layer(std::make_unique<CommandLog>(planners::MakeClassicalController("straight", model),
                                                 &nominal),
                    config);
  const fs::path dir = FreshDir("layer");
  Record(model, &layer, dir, episodes);

  const std::set<std::string> paths = {"analytic", "ipopt", "certified_infeasible"};
  std::int64_t marked = 0, changed = 0, fallbacks = 0, checked = 0;
  for (int e = 0; e < episodes; ++e) {
    std::istringstream lines(ReadFile(dir / core::TrajectoryRecorder::EpisodeFileName(e)));
    std::string line;
    std::getline(lines, line);  // header
    while (std::getline(lines, line)) {
      const nlohmann::json r = nlohmann::json::parse(line);
      for (const nlohmann::json& u : r["uavs"]) {
        const Key key{e, r["t"].get<std::int64_t>(), u["id"].get<int>()};
        const auto it = nominal.find(key);
        if (it == nominal.end()) {  // inactive, or the final record
          EXPECT_FALSE(u.contains("safety")) << "episode " << e << " t " << r["t"];
          continue;
        }
        ++checked;
        const bool differs = ToVec(u["a_cmd"]) != it->second;  // exact: JSON doubles round-trip
        changed += differs;
        EXPECT_EQ(u.contains("safety"), differs) << "episode " << e << " t " << r["t"] << " uav " << u["id"];
        if (!u.contains("safety")) continue;
        ++marked;
        const nlohmann::json& s = u["safety"];
        EXPECT_EQ(ToVec(s["a_nominal"]), it->second);
        EXPECT_EQ(paths.count(s["path"].get<std::string>()), 1u) << s.dump();
        fallbacks += s["fallback"].get<bool>();
      }
    }
  }
  EXPECT_EQ(checked, layer.stats().uav_steps);
  EXPECT_GT(marked, 0) << "the layer never changed a command: the case tests nothing";
  EXPECT_EQ(marked, changed);
  EXPECT_EQ(marked, layer.stats().modified);
  EXPECT_LE(fallbacks, layer.stats().fallbacks);
  fs::remove_all(dir);
}

// The paper's projection with the braking term (fallback: the nominal command, never marked),
// and the CBF mode (fallback: brake, marked as fallback when it changes the command).
INSTANTIATE_TEST_SUITE_P(Modes, RecordedInterventions,
                         ::testing::Values("ipopt,braking_decel=0.5", "cbf"));

TEST(RecordedInterventions, NoneWithoutTheLayerAndTheSameBytes) {
  const core::Model model = core::testing::PaperModel();
  std::string text[2];
  for (int told = 0; told < 2; ++told) {
    auto controller = planners::MakeClassicalController("straight", model);
    const fs::path dir = FreshDir("plain" + std::to_string(told));
    Record(model, controller.get(), dir, 1, told == 1);
    text[told] = ReadFile(dir / core::TrajectoryRecorder::EpisodeFileName(0));
    fs::remove_all(dir);
  }
  EXPECT_GT(text[0].size(), 1000u);
  EXPECT_EQ(text[1].find("\"safety\""), std::string::npos);
  EXPECT_TRUE(text[0] == text[1]) << "a controller without annotations changed the recording";
}

}  // namespace
}  // namespace vp::safety
