// The OMPL options' one parameter table: every key reads back what it sets, the help and the
// summary echo list every key, and validation keeps its messages.

#include "planners/ompl_config.h"

#include "base/config_reader.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace vp::planners {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OmplConfigTable, EveryKeySetsWhatTheEchoReads) {
  const nlohmann::json defaults = OmplParamsJson(OmplConfig{});
  EXPECT_EQ(defaults.size(), 31u);
  EXPECT_EQ(defaults["planner"], "SST");
  EXPECT_EQ(defaults["time_budget_s"], 0.08);
  EXPECT_EQ(defaults["max_iterations"], 0);
  EXPECT_EQ(defaults["fallback"], "brake");
  const std::string help = OmplParamsHelp();
  for (const auto& [key, value] : defaults.items()) {
    EXPECT_NE(help.find("  " + key + " "), std::string::npos) << key;
    // A value other than the default, as text, read back through the echo.
    std::string text;
    nlohmann::json want;
    if (value.is_boolean()) {
      text = value.get<bool>() ? "false" : "true";
      want = !value.get<bool>();
    } else if (value.is_string()) {
      text = key == "planner" ? "RRT" : "potential";
      want = text;
    } else if (value.is_number_integer()) {
      want = value.get<std::int64_t>() + 7;
      text = want.dump();
    } else {
      want = value.get<double>() == 1.0 ? 0.25 : value.get<double>() * 0.5;
      text = want.dump();
    }
    OmplConfig c;
    SetOmplConfigField(key, text, &c);
    EXPECT_EQ(OmplParamsJson(c)[key], want) << key;
    c.Validate();
  }
  OmplConfig{}.Validate();
}

TEST(OmplConfigTable, ValidationMessagesNameFieldValueAndBound) {
  auto bad = [](const std::string& key, const std::string& text) {
    return ErrorOf([&] {
      OmplConfig c;
      SetOmplConfigField(key, text, &c);
      c.Validate();
    });
  };
  EXPECT_EQ(bad("time_budget_s", "0"), "time_budget_s: value 0 must be a finite number > 0");
  EXPECT_EQ(bad("safety_margin", "-0.5"), "safety_margin: value -0.5 must be a finite number >= 0");
  EXPECT_EQ(bad("goal_bias", "1.5"), "goal_bias: value 1.5 must be in [0, 1]");
  EXPECT_EQ(bad("goal_bias", "nan"), "goal_bias: value nan must be in [0, 1]");
  EXPECT_EQ(bad("plan_horizon_s", "inf"), "plan_horizon_s: value inf must be a finite number > 0");
  EXPECT_EQ(bad("max_iterations", "-5"), "max_iterations: value -5 must be >= 0 (0 = no cap)");
  EXPECT_EQ(bad("min_control_steps", "0"), "min_control_steps: value 0 must be >= 1");
  EXPECT_EQ(bad("max_control_steps", "0"), "max_control_steps: value 0 must be >= min_control_steps (1)");
  EXPECT_EQ(bad("retry_interval_steps", "0"), "retry_interval_steps: value 0 must be >= 1");
  EXPECT_EQ(bad("min_control_steps", "4294967296"), "min_control_steps: value 4294967296 is out of range");
  EXPECT_EQ(bad("ompl_seed", "-1"), "ompl_seed: value -1 must be in [0, 2^32)");
  EXPECT_EQ(bad("fallback", "hover"), "fallback: value 'hover' must be 'brake' or 'potential'");
  EXPECT_EQ(bad("planner", "FMT"),
            "planner: value 'FMT' is not a known OMPL planner (known: RRT, SST, KPIECE1, EST, PDST)");
  EXPECT_EQ(bad("cruise_speed", "fast"), "cruise_speed: value 'fast' is not a number");
  EXPECT_EQ(bad("max_iterations", "1.5"), "max_iterations: value '1.5' is not an integer");
  EXPECT_EQ(bad("stop_on_first_solution", "yes"),
            "stop_on_first_solution: value 'yes' is not a boolean (true/false)");
  EXPECT_NE(bad("bogus", "1").find("ompl option 'bogus' is unknown (known: planner, time_budget_s,"),
            std::string::npos);
}

}  // namespace
}  // namespace vp::planners
