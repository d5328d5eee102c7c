// `vertiport plan-bench`: single-UAV landing and takeoff queries through ompl::tools::Benchmark;
// writes OMPL's benchmark log (for ompl_benchmark_statistics.py / Planner Arena) and prints a
// per-planner table.

#include "apps/command.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "planners/ompl_benchmark.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

namespace vp::apps {
namespace {

struct PlanBenchArgs {
  std::string scenario = "data/scenarios/paper.yaml";
  std::string planners = "RRT,SST,KPIECE1,EST,PDST";
  int queries = 20;
  double time_s = 1.0;
  std::uint64_t seed = 1;
  std::string out;
  std::vector<std::string> options;
};

int RunPlanBench(const PlanBenchArgs& args) {
  const core::Model model = core::Model::Load(args.scenario);
  // Fail before the benchmark, not after it.
  const auto parent = std::filesystem::path(args.out).parent_path();
  if (!parent.empty()) io::EnsureWritableDirectory(parent.string());
  planners::PlannerBenchmarkOptions o;
  o.planners.clear();
  std::stringstream list(args.planners);
  for (std::string name; std::getline(list, name, ',');) {
    if (!name.empty()) o.planners.push_back(name);
  }
  o.queries = args.queries;
  o.time_s = args.time_s;
  o.seed = args.seed;
  o.out = args.out;
  std::set<std::string> given;
  for (const std::string& kv : args.options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw io::ConfigError("--set: '" + kv + "' is not key=value");
    if (!given.insert(kv.substr(0, eq)).second) {
      throw io::ConfigError("--set: " + kv.substr(0, eq) + ": option given twice");
    }
    planners::SetOmplConfigField(kv.substr(0, eq), kv.substr(eq + 1), &o.config);
  }
  const planners::PlannerBenchmarkReport report = planners::RunPlannerBenchmark(model, o);
  std::cout << "plan-bench on " << model.config().name << " (" << args.scenario << "), query seed " << args.seed
            << "\n"
            << planners::FormatBenchmarkTable(report, o) << "wrote " << args.out << " (" << report.wall_time_s
            << " s)\n";
  return 0;
}

}  // namespace

void RegisterPlanBench(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<PlanBenchArgs>();
  CLI::App* app = root->add_subcommand("plan-bench", "Benchmark OMPL planners on single-UAV queries (OMPL log format)");
  app->add_option("--scenario", args->scenario, "scenario file")->capture_default_str();
  app->add_option("--planners", args->planners, "comma-separated planners (RRT, SST, KPIECE1, EST, PDST)")
      ->capture_default_str();
  app->add_option("--queries", args->queries, "runs per planner, one query each")
      ->check(CountValidator(1, 100000))
      ->capture_default_str();
  app->add_option("--time", args->time_s, "time limit per run, s")
      ->check(RealRange(1e-3, 3600.0))
      ->capture_default_str();
  app->add_option("--seed", args->seed, "seed of the query episodes")->check(SeedValidator())->capture_default_str();
  app->add_option("--out", args->out, "OMPL benchmark log file (.log)")->required();
  app->add_option("--set", args->options,
                  "planner option key=value (OmplConfig field), repeatable; " +
                      planners::OmplParamsHelp());
  commands->push_back({app, [args]() { return RunPlanBench(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(60, vp::apps::RegisterPlanBench);
