#include "apps/bench/suite.h"

#include "apps/bench/scenario_axes.h"
#include "base/config_reader.h"
#include "base/format.h"
#include "planners/controller_factory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

namespace vp::bench {
namespace {

const core::ControllerRegistry& Registry() {
  static const core::ControllerRegistry r = [] {
    core::ControllerRegistry reg;
    planners::AddClassicalControllers(&reg);
    return reg;
  }();
  return r;
}

class SuiteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("vp_suite_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_ / "suites");
    std::filesystem::create_directories(dir_ / "scenarios");
    // A scenario beside the suite's folder, found through a relative path.
    std::ofstream(dir_ / "scenarios" / "base.yaml")
        << "name: base\nvertiport: " << VP_SOURCE_DIR << "/data/vertiport.yaml\nuav: {count: 6}\n"
        << "nce: {count: 4}\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& body) {
    const std::string path = (dir_ / "suites" / "s.yaml").string();
    std::ofstream(path) << "scenario: ../scenarios/base.yaml\n" << body;
    return path;
  }
  // LoadSuite must throw ConfigError "<file>: <field>: <what>" matching `pattern`.
  void ExpectError(const std::string& body, const std::string& pattern) {
    const std::string path = Write(body);
    try {
      LoadSuite(path, Registry());
      ADD_FAILURE() << "no error for:\n" << body;
    } catch (const io::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_TRUE(std::regex_search(what, std::regex(pattern))) << what << "\n  wanted: " << pattern;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }

  std::filesystem::path dir_;
};

constexpr const char* kControllers = "controllers:\n  - {controller: potential}\n";

TEST_F(SuiteTest, ReadsCellsInOrderWithPathsRelativeToTheSuite) {
  const Suite s = LoadSuite(Write(std::string("episodes: 30\nsweep_episodes: 5\nseed: 9\n") +
                                  "controllers:\n  - {controller: straight, sweeps: false}\n"
                                  "  - {controller: potential, safety: \"ipopt,braking_decel=0.5\", sweep_episodes: 2}\n"
                                  "sweeps:\n  uav.count: [4, 8]\n  link.latency_ms: [0, 12.5]\n"
                                  "points:\n  - {uav.count: 8, nce.count: 16}\n"),
                            Registry());
  EXPECT_EQ(s.scenario, (dir_ / "scenarios" / "base.yaml").lexically_normal().string());
  EXPECT_EQ(s.seed, 9u);
  ASSERT_EQ(s.controllers.size(), 2u);
  EXPECT_FALSE(s.controllers[0].sweeps);
  EXPECT_EQ(s.controllers[1].safety, "ipopt,braking_decel=0.5");
  EXPECT_EQ(s.controllers[1].sweep_episodes, 2);
  ASSERT_EQ(s.variants.size(), 6u);
  EXPECT_EQ(s.variants[0].axis, "base");
  EXPECT_EQ(s.variants[0].episodes, 30);
  EXPECT_TRUE(s.variants[0].all_controllers);
  EXPECT_EQ(s.variants[1].axis, "uav.count");
  EXPECT_EQ(s.variants[1].value, "4");
  EXPECT_EQ(s.variants[1].config.num_uavs, 4);
  EXPECT_EQ(s.variants[1].config.num_nces, 4);  // the other axes stay at the base
  EXPECT_EQ(s.variants[1].episodes, 5);
  EXPECT_EQ(s.variants[4].value, "12.5");
  EXPECT_DOUBLE_EQ(s.variants[4].config.link.latency_ms, 12.5);
  EXPECT_EQ(s.variants[4].config.num_uavs, 6);
  EXPECT_EQ(s.variants[5].axis, "uav.count&nce.count");
  EXPECT_EQ(s.variants[5].value, "8&16");
  EXPECT_EQ(s.variants[5].config.num_nces, 16);
  const Suite o = LoadSuite(Write(std::string("episodes: 30\n") + kControllers), Registry(), 3);
  EXPECT_EQ(o.variants[0].episodes, 3);
  ExpectError("controllers:\n  - {controller: potential, sweep_episodes: 0}\n", "controllers\\[0\\]\\.sweep_episodes");
}

TEST_F(SuiteTest, FileArgumentsOfControllersAreResolvedAgainstTheSuite) {
  core::ControllerRegistry r;
  r.Add({"policy:", "policy:<policy file>", "test", nullptr});
  r.Add({"ompl:", "ompl:<SST>", "test", nullptr});
  const std::string path =
      Write("controllers:\n  - {controller: \"policy:../p/x.pt\"}\n  - {controller: \"ompl:SST\"}\n");
  const Suite s = LoadSuite(path, r);
  EXPECT_EQ(s.controllers[0].controller, "policy:../p/x.pt");
  EXPECT_EQ(s.controllers[0].controller_resolved, "policy:" + (dir_ / "p" / "x.pt").lexically_normal().string());
  EXPECT_EQ(s.controllers[1].controller_resolved, "ompl:SST");
}

// `policies: [FILE, ...]`: a multi-seed row, one run per file, each resolved against the suite.
TEST_F(SuiteTest, PoliciesMakeAMultiSeedRow) {
  core::ControllerRegistry r;
  planners::AddClassicalControllers(&r);
  r.Add({"dream:", "dream:<policy file>", "test", nullptr});
  r.Add({"nno:", "nno:<policy file>", "test", nullptr});
  std::filesystem::create_directories(dir_ / "p");
  for (const char* f : {"a.pt", "b.pt", "c.pt"}) std::ofstream(dir_ / "p" / f) << "x";
  const Suite s = LoadSuite(Write("controllers:\n  - {controller: potential}\n"
                                  "  - {controller: dream, policies: [../p/a.pt, ../p/b.pt, ../p/c.pt]}\n"
                                  "  - {controller: dream, policies: [../p/b.pt, ../p/c.pt], label: dream-b, safety: cbf}\n"),
                            r);
  ASSERT_EQ(s.controllers.size(), 3u);
  EXPECT_FALSE(s.controllers[0].multi_seed());
  EXPECT_EQ(s.controllers[0].runs(), 1);
  EXPECT_EQ(s.controllers[0].Run(0).controller_resolved, "potential");
  const SuiteController& d = s.controllers[1];
  EXPECT_TRUE(d.multi_seed());
  EXPECT_EQ(d.controller, "dream");
  EXPECT_EQ(d.runs(), 3);
  EXPECT_EQ(d.policies, (std::vector<std::string>{"../p/a.pt", "../p/b.pt", "../p/c.pt"}));
  EXPECT_EQ(d.runs_resolved[1], "dream:" + (dir_ / "p" / "b.pt").lexically_normal().string());
  EXPECT_EQ(d.Run(2).controller_resolved, "dream:" + (dir_ / "p" / "c.pt").lexically_normal().string());
  EXPECT_EQ(d.Run(2).controller, "dream");
  EXPECT_EQ(s.controllers[2].controller, "dream-b");  // the label names the rows
  EXPECT_EQ(s.controllers[2].runs(), 2);

  // Bad entries: "<file>: controllers[i].policies...: <what>", one line.
  auto expect_error = [&](const std::string& body, const std::string& pattern) {
    const std::string path = Write(body);
    try {
      LoadSuite(path, r);
      ADD_FAILURE() << "no error for:\n" << body;
    } catch (const io::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_TRUE(std::regex_search(what, std::regex(pattern))) << what << "\n  wanted: " << pattern;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  expect_error("controllers:\n  - {controller: dream, policies: []}\n",
               "controllers\\[0\\]\\.policies: must be a non-empty list of policy files$");
  expect_error("controllers:\n  - {controller: dream, policies: ../p/a.pt}\n",
               "controllers\\[0\\]\\.policies: must be a non-empty list");
  expect_error("controllers:\n  - {controller: potential, policies: [../p/a.pt]}\n",
               "controllers\\[0\\]\\.policies: controller 'potential' takes no policy file \\(policies need one of: dream, nno\\)$");
  expect_error("controllers:\n  - {controller: \"dream:../p/a.pt\", policies: [../p/a.pt]}\n",
               "controllers\\[0\\]\\.policies: controller 'dream:../p/a.pt' takes no policy file");
  expect_error("controllers:\n  - {controller: nno, policies: [../p/a.pt, ../p/missing.pt]}\n",
               "controllers\\[0\\]\\.policies\\[1\\]: file '../p/missing.pt' does not exist");
  expect_error("controllers:\n  - {controller: nno, policies: [../p/a.pt, ../p/a.pt]}\n",
               "controllers\\[0\\]\\.policies\\[1\\]: file '../p/a.pt' is listed twice$");
  expect_error("controllers:\n  - {controller: dream, policies: [../p/a.pt]}\n  - {controller: dream, policies: [../p/b.pt]}\n",
               "controllers\\[1\\]\\.controller: 'dream' with safety 'none' is listed twice \\(a `label:`");
  expect_error("controllers:\n  - {controller: dream, policies: [../p/a.pt], label: \"\"}\n",
               "controllers\\[0\\]\\.label: must not be empty");
}

// The runs of a multi-seed row must agree in encoder and sensing range (the networks as
// `describe-policy --json` gives them; here made up per file name).
TEST(RunNetworksTest, EncoderAndSensingRangeMustAgree) {
  SuiteController c;
  c.controller = "dream";
  c.policies = {"a.pt", "b.pt", "wide.pt", "nno.pt"};
  for (const std::string& f : c.policies) c.runs_resolved.push_back("dream:/p/" + f);
  auto describe = [](const std::string& file) {
    nlohmann::json n = {{"encoder", "dream"}, {"sensing_range_m", 1.5}, {"hidden", {64, 64}}};
    if (file == "/p/wide.pt") n["sensing_range_m"] = 3.0;
    if (file == "/p/nno.pt") n["encoder"] = "nno";
    if (file == "/p/b.pt") n["hidden"] = {128, 128};  // other fields may differ
    return n;
  };
  auto message = [&](const SuiteController& row) {
    try {
      CheckRunNetworks(row, describe);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(c), "policies[2]: sensing_range_m: value 3.0 of 'wide.pt' differs from 1.5 of policies[0] 'a.pt'");
  c.policies.erase(c.policies.begin() + 2);
  c.runs_resolved.erase(c.runs_resolved.begin() + 2);
  EXPECT_EQ(message(c), "policies[2]: encoder: value \"nno\" of 'nno.pt' differs from \"dream\" of policies[0] 'a.pt'");
  c.policies.pop_back();
  c.runs_resolved.pop_back();
  EXPECT_EQ(message(c), "");
  EXPECT_EQ(message(SuiteController{}), "");  // an ordinary row: nothing to compare
}

TEST_F(SuiteTest, BadSuitesNameFileAndField) {
  ExpectError("episodes: 5\n", "controllers: is required");
  ExpectError("controllers: []\n", "controllers: must be a non-empty list");
  ExpectError("controllers:\n  - {controller: warp}\n", "controllers\\[0\\]\\.controller: unknown controller 'warp'");
  ExpectError("controllers:\n  - {controller: potential, safty: none}\n", "controllers\\[0\\]\\.safty");
  ExpectError("controllers:\n  - {controller: potential}\n  - {controller: potential}\n", "listed twice");
  ExpectError(std::string(kControllers) + "episodes: 0\n", "episodes: .*0");
  ExpectError(std::string(kControllers) + "sweeps:\n  uav.speed: [1]\n", "sweeps.uav.speed: unknown axis \\(known: uav.count");
  ExpectError(std::string(kControllers) + "sweeps:\n  uav.count: []\n", "sweeps.uav.count: must be a non-empty list");
  ExpectError(std::string(kControllers) + "sweeps:\n  uav.count: [4, 0]\n", "sweeps.uav.count\\[1\\]: value 0 must be in \\[1, 1000\\]");
  ExpectError(std::string(kControllers) + "sweeps:\n  uav.count: [4.5]\n", "sweeps.uav.count\\[0\\]: value 4.5 must be an integer");
  ExpectError(std::string(kControllers) + "sweeps:\n  nce.count: [2, 2]\n", "sweeps.nce.count\\[1\\]: value listed twice");
  ExpectError(std::string(kControllers) + "sweeps:\n  link.loss: [0.5, 1]\n", "sweeps.link.loss\\[1\\]: value 1 must be in \\[0, 1\\)");
  ExpectError(std::string(kControllers) + "sweeps:\n  link.latency_ms: [-1]\n", "sweeps.link.latency_ms\\[0\\]: value -1");
  ExpectError(std::string(kControllers) + "sweeps:\n  nce.speed: [fast]\n", "sweeps.nce.speed\\[0\\]: value 'fast' is not a number");
  // More UAVs than pads: the scenario model's own check, said against the suite's field.
  ExpectError(std::string(kControllers) + "sweeps:\n  uav.count: [4, 40]\n", "sweeps.uav.count\\[1\\]: .*uav.count: value 40 exceeds");
  ExpectError(std::string(kControllers) + "points:\n  - {uav.count: 8, link.loss: 2}\n", "points\\[0\\].link.loss: value 2");
  ExpectError(std::string(kControllers) + "sweep:\n  uav.count: [4]\n", "sweep: ");
  ExpectError("controllers:\n  - {controller: potential, sweeps: false}\nsweeps:\n  uav.count: [4]\n",
              "controllers: no controller has sweeps: true");
}

TEST_F(SuiteTest, ScalarFieldsComeFromTheParamTable) {
  EXPECT_EQ(io::ParamNames(SuiteParams()),
            (std::vector<std::string>{"scenario", "episodes", "sweep_episodes", "block_episodes", "seed"}));
  const Suite defaults = LoadSuite(Write(kControllers), Registry());
  const SuiteConfig table_defaults;
  EXPECT_EQ(defaults.episodes, table_defaults.episodes);
  EXPECT_EQ(defaults.sweep_episodes, defaults.episodes);  // absent: as episodes
  EXPECT_EQ(defaults.block_episodes, table_defaults.block_episodes);
  EXPECT_EQ(defaults.seed, table_defaults.seed);
  const Suite s = LoadSuite(Write(std::string("episodes: 7\nblock_episodes: 2\nseed: 18446744073709551615\n") + kControllers),
                            Registry());
  EXPECT_EQ(s.episodes, 7);
  EXPECT_EQ(s.sweep_episodes, 7);
  EXPECT_EQ(s.block_episodes, 2);
  EXPECT_EQ(s.seed, 18446744073709551615u);
  // The help of `vertiport params`: bounds and the default of sweep_episodes (as episodes).
  const std::string help = io::ParamsHelp(SuiteParams(), SuiteConfig{});
  EXPECT_NE(help.find("  episodes [episodes] in [1, 1000000], default 100: "), std::string::npos) << help;
  EXPECT_NE(help.find("  sweep_episodes [episodes] in [1, 1000000], default 100: "), std::string::npos) << help;
  // Messages "<file>: <field>: value '<v>' <rule>".
  ExpectError("controllers:\n  - {controller: potential}\nepisodes: 0\n", "episodes: value '0' must be in \\[1, 1000000\\]$");
  ExpectError(std::string(kControllers) + "sweep_episodes: 1000001\n", "sweep_episodes: value '1000001' must be in \\[1, 1000000\\]$");
  ExpectError(std::string(kControllers) + "block_episodes: many\n", "block_episodes: expected an integer, got 'many'$");
  ExpectError(std::string(kControllers) + "seed: -1\n", "seed: expected a non-negative integer");
  const std::string path = (dir_ / "suites" / "no_scenario.yaml").string();
  std::ofstream(path) << kControllers;
  try {
    LoadSuite(path, Registry());
    ADD_FAILURE() << "a suite without scenario loaded";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": scenario: is required but missing");
  }
}

// Every suite shipped in data/suites/ loads (learned families stand in: they are not made).
TEST_F(SuiteTest, ShippedSuitesLoad) {
  core::ControllerRegistry r;
  planners::AddClassicalControllers(&r);
  r.Add({"dream:", "dream:<policy file>", "test", nullptr});
  r.Add({"nno:", "nno:<policy file>", "test", nullptr});
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(VP_SOURCE_DIR) + "/data/suites")) {
    if (entry.path().extension() != ".yaml") continue;
    const Suite s = LoadSuite(entry.path().string(), r);
    EXPECT_FALSE(s.controllers.empty()) << entry.path();
    EXPECT_GE(s.sweep_episodes, 1) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 1);
}

TEST_F(SuiteTest, AxisTableCoversTheIssueAxes) {
  for (const char* name : {"uav.count", "nce.count", "nce.speed", "link.latency_ms", "link.jitter_ms", "link.loss"}) {
    const ScenarioAxis* axis = FindScenarioAxis(name);
    ASSERT_NE(axis, nullptr) << name;
    core::ScenarioConfig c;
    ApplyScenarioAxis(*axis, axis->integer ? 3 : 0.25, "x", &c);
    EXPECT_DOUBLE_EQ(axis->get(c), axis->integer ? 3 : 0.25) << name;
  }
  EXPECT_EQ(FindScenarioAxis("uav.radius"), nullptr);
}

// The axis table and the scenario reader accept and reject the same values: each probe is
// written into a scenario file (`uav: {count: v}` for `uav.count`) and applied through the
// table.
TEST_F(SuiteTest, AxisTableValidatesAsTheScenarioReader) {
  for (const ScenarioAxis& axis : ScenarioAxes()) {
    const std::string group = axis.name.substr(0, axis.name.find('.'));
    const std::string key = axis.name.substr(axis.name.find('.') + 1);
    const double hi = std::isfinite(axis.hi) ? axis.hi : 1e300;
    for (const double v : {axis.lo - 1.0, axis.lo - 1e-9, axis.lo, axis.lo + 0.5, axis.lo + 1.0,
                           hi - 1e-3, hi, hi + 1.0, 1e7}) {
      const std::string path = (dir_ / "probe.yaml").string();
      std::ofstream(path) << "vertiport: x.yaml\n" << group << ": {" << key << ": " << io::Format("%.17g", v) << "}\n";
      bool reader_ok = true, table_ok = true;
      try {
        core::LoadScenarioConfig(path);
      } catch (const io::ConfigError&) {
        reader_ok = false;
      }
      try {
        core::ScenarioConfig c;
        ApplyScenarioAxis(axis, v, "probe", &c);
      } catch (const io::ConfigError&) {
        table_ok = false;
      }
      EXPECT_EQ(reader_ok, table_ok) << axis.name << " = " << io::Format("%.17g", v);
    }
  }
}

}  // namespace
}  // namespace vp::bench
