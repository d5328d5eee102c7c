// Scenario files: defaults, and every kind of bad input rejected with file, field and value.

#include "base/config_reader.h"
#include "core/scenario.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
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
// Bounds and rules of the parameter table, as the file reader reports them.
TEST_F(ScenarioFileTest, LandingProbabilityAboveOne) {
  ExpectError("uav: {landing_probability: 1.5}\n", "uav.landing_probability: value '1.5' must be in \\[0, 1\\]");
}
TEST_F(ScenarioFileTest, LinkLossOfOne) { ExpectError("link: {loss: 1}\n", "link.loss: value '1' must be in \\[0, 1\\)"); }
TEST_F(ScenarioFileTest, LinkLatencyAboveTheCap) {
  ExpectError("link: {latency_ms: 2e6}\n", "link.latency_ms: value '2e6' must be in \\[0, 1e6\\]");
}
TEST_F(ScenarioFileTest, NegativeStartRadius) {
  ExpectError("uav: {start_radius: -1}\n", "uav.start_radius: value '-1' must be");
}
TEST_F(ScenarioFileTest, UnknownBoundaryReading) {
  ExpectError("reward: {boundary_per: episode}\n", "reward.boundary_per: value 'episode' must be step or exit");
}
TEST_F(ScenarioFileTest, UnknownRewardUnit) {
  ExpectError("reward: {unit: minute}\n", "reward.unit: value 'minute' must be step or second");
}
TEST_F(ScenarioFileTest, HorizonNotAnInteger) {
  ExpectError("horizon_steps: 1.5\n", "horizon_steps: expected an integer, got '1.5'");
}
TEST_F(ScenarioFileTest, MissingVertiportKey) {
  const auto path = dir_ / "scenario.yaml";
  std::ofstream(path) << "dt: 0.1\n";
  EXPECT_THROW(
      {
        try {
          LoadScenarioConfig(path.string());
        } catch (const io::ConfigError& e) {
          EXPECT_NE(std::string(e.what()).find("scenario.yaml: vertiport: is required but missing"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      io::ConfigError);
}

// The summary.json echo holds every field of the table: written back as a scenario file (JSON
// is YAML) it reads as the same scenario, edited fields included.
TEST_F(ScenarioFileTest, TheEchoReadsBackAsTheSameScenario) {
  ScenarioConfig c = LoadScenarioConfig("data/scenarios/paper.yaml");
  c.vertiport_file = std::filesystem::absolute(c.vertiport_file).string();
  c.nce_speed = 0.3;
  c.reward.unit = RewardUnit::kPerSecond;
  c.link.loss = 0.25;
  c.airspace_lo = Vec3(-4.0, -4.5, 0.5);
  c.seed = 18446744073709551615ull;
  const nlohmann::json echo = ScenarioParamsJson(c);
  EXPECT_EQ(echo["nce"]["speed"], 0.3);
  EXPECT_EQ(echo["reward"]["unit"], "second");
  const auto path = dir_ / "echo.yaml";
  std::ofstream(path) << echo.dump(2) << "\n";
  const ScenarioConfig back = LoadScenarioConfig(path.string());
  EXPECT_EQ(ScenarioParamsJson(back), echo);
  EXPECT_EQ(back.reward.unit, RewardUnit::kPerSecond);
  EXPECT_EQ(back.seed, c.seed);
}

// A config built in code (Python overrides, sweeps, tests) gets the file's checks.
TEST(ScenarioTest, AModelBuiltInCodeIsValidated) {
  ScenarioConfig c = LoadScenarioConfig("data/scenarios/paper.yaml");
  const geometry::VertiportStructure structure = geometry::VertiportStructure::Load(c.vertiport_file);
  auto error = [&](const ScenarioConfig& config) {
    try {
      Model(config, structure);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ScenarioConfig bad = c;
  bad.nce_speed = -1.0;
  EXPECT_EQ(error(bad), "scenario 'paper': nce.speed: value -1 must be >= 0");
  bad = c;
  bad.sensing_range = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error(bad), "scenario 'paper': sensing_range: value inf must be > 0");
  bad = c;
  bad.airspace_hi.z() = bad.airspace_lo.z();
  EXPECT_EQ(error(bad), "scenario 'paper': airspace: lo must be below hi on every axis");
  EXPECT_EQ(error(c), "no error");
}

// Flat names (Python keyword arguments) reach nested fields by alias, with the table's bounds.
TEST(ScenarioTest, FlatOverridesUseTheTablesNamesAndBounds) {
  ScenarioConfig c;
  SetScenarioField(&c, "num_uavs", 3, "w");
  SetScenarioField(&c, "nce_speed", 0.5, "w");
  SetScenarioField(&c, "reward_step", -1.0, "w");
  SetScenarioField(&c, "link_loss", 0.5, "w");
  SetScenarioField(&c, "sensing_range", 1.5, "w");
  EXPECT_EQ(c.num_uavs, 3);
  EXPECT_EQ(c.nce_speed, 0.5);
  EXPECT_EQ(c.reward.step, -1.0);
  EXPECT_EQ(c.link.loss, 0.5);
  EXPECT_EQ(c.sensing_range, 1.5);
  auto error = [&](const std::string& key, double v) {
    try {
      SetScenarioField(&c, key, v, "override '" + key + "'");
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("num_nces", 2.5), "override 'num_nces': value 2.5 must be an integer in [0, 1000]");
  EXPECT_EQ(error("landing_probability", 2), "override 'landing_probability': value 2 must be in [0, 1]");
  EXPECT_EQ(error("dt", std::nan("")), "override 'dt': value nan is not finite");
  EXPECT_EQ(error("uav.count", 2).find("override 'uav.count': unknown (known: dt, horizon_steps, num_uavs,"), 0u);
  const std::vector<std::string>& names = ScenarioOverrideNames();
  EXPECT_EQ(std::count(names.begin(), names.end(), "seed"), 0);
  EXPECT_EQ(std::count(names.begin(), names.end(), "link_latency_ms"), 1);
}

TEST(ScenarioTest, MissingScenarioFile) {
  EXPECT_THROW(Model::Load("data/scenarios/does_not_exist.yaml"), io::ConfigError);
}

}  // namespace
}  // namespace vp::core
