// The safety layer's parameter strings and YAML files: one declaration per field, so both
// forms, validation and the summary echo agree.

#include "base/config_reader.h"
#include "safety/safety_spec.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace vp::safety {
namespace {

std::string ErrorOf(const std::string& spec) {
  try {
    ParseSafetySpec(spec);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SafetySpec, NoneMakesNoLayer) { EXPECT_FALSE(ParseSafetySpec("none").has_value()); }

TEST(SafetySpec, IpoptIsThePapersConstraintWithTheControllersSensing) {
  const SafetyConfig c = *ParseSafetySpec("ipopt");
  EXPECT_EQ(c.mode, SafetyMode::kProjection);
  EXPECT_EQ(c.problem.braking_decel, 0.0);
  EXPECT_EQ(c.problem.cbf_gamma, 1.0);
  EXPECT_FALSE(c.sensing_range.has_value());
  EXPECT_EQ(c.fallback, FallbackMode::kNominal);
}

TEST(SafetySpec, KeysSetTheirFields) {
  const SafetyConfig c =
      *ParseSafetySpec("ipopt,braking_decel=0.5,sensing_range=1.5,fallback=brake,max_iterations=7");
  EXPECT_EQ(c.problem.braking_decel, 0.5);
  EXPECT_EQ(*c.sensing_range, 1.5);
  EXPECT_EQ(c.fallback, FallbackMode::kBrake);
  EXPECT_EQ(c.ipopt.max_iterations, 7);
  EXPECT_EQ(*ParseSafetySpec("ipopt,sensing_range=inf")->sensing_range,
            std::numeric_limits<double>::infinity());
  EXPECT_FALSE(ParseSafetySpec("ipopt,sensing_range=controller")->sensing_range.has_value());
  const SafetyConfig cbf = *ParseSafetySpec("cbf,gamma=0.25");
  EXPECT_EQ(cbf.mode, SafetyMode::kCbf);
  EXPECT_EQ(cbf.problem.cbf_gamma, 0.25);
}

TEST(SafetySpec, BadSpecsNameTheKeyAndTheValue) {
  EXPECT_NE(ErrorOf("qp").find("--safety: mode 'qp'"), std::string::npos) << ErrorOf("qp");
  EXPECT_NE(ErrorOf("ipopt,foo=1").find("foo: unknown safety parameter (known: sensing_range"),
            std::string::npos)
      << ErrorOf("ipopt,foo=1");
  EXPECT_NE(ErrorOf("ipopt,margin=-1").find("margin: value -1.0 must be in [0, inf)"),
            std::string::npos)
      << ErrorOf("ipopt,margin=-1");
  EXPECT_NE(ErrorOf("ipopt,margin=abc").find("margin: value 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ipopt,margin=0.1,margin=0.2").find("margin: given more than once"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ipopt,gamma=0.5").find("gamma: only the cbf mode"), std::string::npos);
  EXPECT_NE(ErrorOf("cbf,gamma=0").find("gamma: value 0.0 must be in (0, 1]"), std::string::npos)
      << ErrorOf("cbf,gamma=0");
  EXPECT_NE(ErrorOf("ipopt,sensing_range=0").find("sensing_range: value 0.0"), std::string::npos);
  EXPECT_NE(ErrorOf("ipopt,fallback=stop").find("fallback: value \"stop\" is not one of"),
            std::string::npos)
      << ErrorOf("ipopt,fallback=stop");
  EXPECT_NE(ErrorOf("ipopt,max_iterations=1.5").find("max_iterations: value '1.5'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ipopt,margin").find("is not key=value"), std::string::npos);
}

TEST(SafetySpec, AYamlFileEqualsTheSameKeysOnTheCommandLine) {
  const core::testing::ScopedTempDir dir("safety_spec");
  const std::string path = dir.File("layer.yaml");
  std::ofstream(path) << "mode: cbf\ngamma: 0.4\nbraking_decel: 0.8\nsensing_range: 1.5\n";
  const nlohmann::json from_file = SafetyParamsJson(*ParseSafetySpec(path));
  const nlohmann::json from_line =
      SafetyParamsJson(*ParseSafetySpec("cbf,gamma=0.4,braking_decel=0.8,sensing_range=1.5"));
  EXPECT_EQ(from_file, from_line);
  std::ofstream(path) << "mode: ipopt\nbraking: 0.8\n";
  EXPECT_NE(ErrorOf(path).find(path + ": braking: unknown"), std::string::npos) << ErrorOf(path);
  std::ofstream(path) << "mode: ipopt\nmargin: [1, 2]\n";
  EXPECT_NE(ErrorOf(path).find("margin: must be a scalar"), std::string::npos) << ErrorOf(path);
}

TEST(SafetySpec, TheEchoReadsBackToTheSameConfig) {
  const SafetyConfig c = *ParseSafetySpec("cbf,gamma=0.2,sensing_range=inf,analytic_projection=false");
  const nlohmann::json j = SafetyParamsJson(c);
  EXPECT_EQ(j["mode"], "cbf");
  EXPECT_EQ(j["sensing_range"], "inf");
  EXPECT_EQ(j["analytic_projection"], false);
  std::string spec = j["mode"].get<std::string>();
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "mode") continue;
    spec += "," + it.key() + "=" +
            (it->is_string() ? it->get<std::string>() : it->dump());
  }
  EXPECT_EQ(SafetyParamsJson(*ParseSafetySpec(spec)), j) << spec;
}

// The table drives every form: each declared key, set alone to a value that is not its
// default, comes back in the echo under its own name with that value, leaves every other field
// at its default, reads the same from a YAML file and shows in the help. A field added to the
// table without a line here fails the key-set comparison.
TEST(SafetySpec, EveryKeyParsesAndEchoesOnItsOwnField) {
  const std::vector<std::pair<std::string, nlohmann::json>> values = {
      {"sensing_range", 2.5},      {"braking_decel", 0.25},      {"gamma", 0.7},
      {"margin", 0.05},            {"nearby_slack", 1.25},       {"max_constraints", 5},
      {"limit_shrink", 0.005},     {"fallback", "nominal"},      {"analytic_projection", false},
      {"analytic_collision_rows", 1}, {"time_budget_ms", 12.5},  {"max_iterations", 77},
      {"tolerance", 1e-05},        {"constraint_tolerance", 2e-05}, {"mu_strategy", "adaptive"},
      {"mu_init", 0.01},           {"bound_push", 0.001},
  };
  const nlohmann::json defaults = SafetyParamsJson(*ParseSafetySpec("cbf"));
  std::set<std::string> declared, listed;
  for (auto it = defaults.begin(); it != defaults.end(); ++it) {
    if (it.key() != "mode") declared.insert(it.key());
  }
  const core::testing::ScopedTempDir dir("safety_spec_keys");
  const std::string path = dir.File("layer.yaml");
  const std::string help = SafetyParamsHelp();
  for (const auto& [key, value] : values) {
    listed.insert(key);
    const std::string text = value.is_string() ? value.get<std::string>() : value.dump();
    ASSERT_NE(defaults[key], value) << key << ": pick a value other than the default";
    nlohmann::json expected = defaults;
    expected[key] = value;
    EXPECT_EQ(SafetyParamsJson(*ParseSafetySpec("cbf," + key + "=" + text)), expected) << key;
    std::ofstream(path) << "mode: cbf\n" << key << ": " << text << "\n";
    EXPECT_EQ(SafetyParamsJson(*ParseSafetySpec(path)), expected) << key;
    EXPECT_NE(help.find("\n  " + key + " "), std::string::npos) << key;
  }
  EXPECT_EQ(listed, declared);
}

TEST(SafetySpec, HelpListsEveryKey) {
  const std::string help = SafetyParamsHelp();
  for (const char* key : {"sensing_range", "braking_decel", "gamma", "fallback", "time_budget_ms"}) {
    EXPECT_NE(help.find(key), std::string::npos) << key;
  }
}

}  // namespace
}  // namespace vp::safety
