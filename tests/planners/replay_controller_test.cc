// replay:<file> flies exactly the commands of its file (hexadecimal floats are exact) and
// rejects malformed files naming the file and the line.

#include "base/config_reader.h"
#include "core/runner.h"
#include "planners/controller_factory.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace vp::planners {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  static const core::testing::ScopedTempDir dir("replay");  // removed at exit
  const std::string path = dir.File(name);
  std::ofstream(path) << text;
  return path;
}

TEST(ReplayControllerTest, FliesTheFileExactlyAndMatchesTheSameCommandsStepped) {
  const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  const int n = model.config().num_uavs;
  // Episode 0 of seed 3, 40 steps of a command pattern with non-representable decimals.
  std::string text = "vertiport-replay 1 " + std::to_string(n) + "\n";
  std::vector<std::vector<core::Vec3>> commands;
  char buf[64];
  for (int t = 0; t < 40; ++t) {
    std::vector<core::Vec3> a(n);
    text += "0 " + std::to_string(t);
    for (int i = 0; i < n; ++i) {
      a[i] = core::Vec3(0.1 * (i - 2.5), -0.3 + 0.01 * t, 0.7 * ((t + i) % 3 - 1) / 3.0);
      for (int k = 0; k < 3; ++k) {
        std::snprintf(buf, sizeof(buf), " %a", a[i][k]);
        text += buf;
      }
    }
    text += "\n";
    commands.push_back(a);
  }
  auto replay = MakeClassicalController("replay:" + Write("ok.txt", text), model);
  ASSERT_NE(replay, nullptr);

  core::EpisodeState by_replay, by_hand;
  core::StepResult result;
  core::ResetEpisode(model, 3, 0, &by_replay);
  core::ResetEpisode(model, 3, 0, &by_hand);
  replay->BeginEpisode(model, by_replay);
  std::vector<core::Vec3> actions(n);
  for (int t = 0; t < 40 && !by_replay.done; ++t) {
    replay->Act(model, by_replay, nullptr, &actions);
    for (int i = 0; i < n; ++i) EXPECT_EQ(actions[i], commands[t][i]) << "t " << t << " uav " << i;
    core::Step(model, actions, &by_replay, &result);
    core::Step(model, commands[t], &by_hand, &result);
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(by_replay.uavs[i].p, by_hand.uavs[i].p);
      ASSERT_EQ(by_replay.uavs[i].v, by_hand.uavs[i].v);
    }
  }
  // Past the file's data is an input error, not silent hovering.
  if (!by_replay.done) {
    EXPECT_THROW(replay->Act(model, by_replay, nullptr, &actions), io::ConfigError);
  }
}

TEST(ReplayControllerTest, RejectsMalformedFiles) {
  const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  auto expect_error = [&](const std::string& name, const std::string& text, const std::string& part) {
    const std::string path = Write(name, text);
    try {
      MakeClassicalController("replay:" + path, model);
      ADD_FAILURE() << name << ": no error";
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  const std::string zeros18 = " 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0";
  expect_error("magic.txt", "replay 1 6\n", "line 1");
  expect_error("uavs.txt", "vertiport-replay 1 4\n", "written for 4 UAVs");
  expect_error("short.txt", "vertiport-replay 1 6\n0 0 1 2 3\n", "line 2: expected 18 numbers");
  expect_error("long.txt", "vertiport-replay 1 6\n0 0" + zeros18 + " 7\n", "line 2: more than 18");
  expect_error("word.txt", "vertiport-replay 1 6\n0 0 x" + zeros18.substr(2) + "\n", "line 2");
  expect_error("twice.txt", "vertiport-replay 1 6\n0 0" + zeros18 + "\n0 0" + zeros18 + "\n", "given twice");
  EXPECT_THROW(MakeClassicalController("replay:/no/such/file", model), io::ConfigError);
}

}  // namespace
}  // namespace vp::planners
