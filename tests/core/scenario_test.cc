// Scenario files: defaults, and every kind of bad input rejected with file, field and value.

#include "core/base/config_reader.h"
#include "core/scenario.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

namespace vp::core {
namespace {

class ScenarioFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir(std::string("scenario_") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::copy_file("data/vertiport.yaml", dir_ / "vertiport.yaml",
                               std::filesystem::copy_options::overwrite_existing);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& body) {
    const auto path = dir_ / "scenario.yaml";
    std::ofstream(path) << "vertiport: vertiport.yaml\n" << body;
    return path.string();
  }

  void ExpectError(const std::string& body, const std::string& pattern) {
    const std::string path = Write(body);
    try {
      Model::Load(path);
      FAIL() << "no error for:\n" << body;
    } catch (const io::ConfigError& e) {
      EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern)))
          << "message '" << e.what() << "' does not match '" << pattern << "'";
    }
  }

  std::filesystem::path dir_;
};

TEST(ScenarioTest, PaperScenarioHasTheTableIValues) {
  const Model m = Model::Load("data/scenarios/paper.yaml");
  const ScenarioConfig& c = m.config();
  EXPECT_EQ(c.num_uavs, 6);
  EXPECT_EQ(c.num_nces, 4);
  EXPECT_DOUBLE_EQ(c.dt, 0.1);
  EXPECT_EQ(c.horizon_steps, 500);
  EXPECT_DOUBLE_EQ(c.v_max, 1.0);
  EXPECT_DOUBLE_EQ(c.a_max, 1.0);
  EXPECT_DOUBLE_EQ(c.uav_radius, 0.1);
  EXPECT_DOUBLE_EQ(c.nce_radius, 0.25);
  EXPECT_DOUBLE_EQ(c.nce_speed, 0.1);
  EXPECT_DOUBLE_EQ(c.delta, 0.1);
  EXPECT_DOUBLE_EQ(c.eps_dis, 0.1);
  EXPECT_DOUBLE_EQ(c.eps_spd, 0.2);
  EXPECT_DOUBLE_EQ(c.reward.success, 100.0);
  EXPECT_DOUBLE_EQ(c.reward.step, -2.0);
  EXPECT_EQ(m.num_components(), 14);
  EXPECT_EQ(Model::Load("data/scenarios/train.yaml").config().num_uavs, 4);
}

TEST_F(ScenarioFileTest, MinimalFileTakesTheDefaults) {
  const Model m = Model::Load(Write(""));
  EXPECT_EQ(m.config().num_uavs, 6);
}

TEST_F(ScenarioFileTest, UnknownKey) { ExpectError("horizon: 10\n", "scenario.yaml: horizon: unknown field"); }
TEST_F(ScenarioFileTest, UnknownNestedKey) {
  ExpectError("uav: {count: 2, speed: 3}\n", "uav.speed: unknown field");
}
TEST_F(ScenarioFileTest, NegativeCount) {
  ExpectError("nce: {count: -1}\n", "nce.count: value '-1' must be in \\[0, 1000\\]");
}
TEST_F(ScenarioFileTest, MoreUavsThanPads) {
  ExpectError("uav: {count: 9}\n", "uav.count: value 9 exceeds the 8 pads");
}
TEST_F(ScenarioFileTest, NonFiniteValue) { ExpectError("dt: .nan\n", "dt: value '.nan' must be > 0"); }
TEST_F(ScenarioFileTest, InfiniteValue) { ExpectError("delta: .inf\n", "delta: value '.inf' must be >= 0"); }
TEST_F(ScenarioFileTest, ZeroRadius) { ExpectError("uav: {radius: 0}\n", "uav.radius: value '0' must be > 0"); }
TEST_F(ScenarioFileTest, NotANumber) { ExpectError("eps_dis: close\n", "eps_dis: expected a number, got 'close'"); }
TEST_F(ScenarioFileTest, MalformedYaml) { ExpectError("uav: {count: 2\n", "scenario.yaml: malformed YAML"); }
TEST_F(ScenarioFileTest, BadAirspace) {
  ExpectError("airspace: {lo: [0, 0, 0], hi: [0, 1, 1]}\n", "airspace: lo must be below hi");
}
TEST_F(ScenarioFileTest, MissingVertiportFile) {
  const auto path = dir_ / "scenario.yaml";
  std::ofstream(path) << "vertiport: nowhere.yaml\n";
  try {
    Model::Load(path.string());
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere.yaml: cannot open file"), std::string::npos) << e.what();
  }
}
TEST(ScenarioTest, MissingScenarioFile) {
  EXPECT_THROW(Model::Load("data/scenarios/does_not_exist.yaml"), io::ConfigError);
}

}  // namespace
}  // namespace vp::core
