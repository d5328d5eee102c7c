#pragma once
/// Single-UAV planner benchmarks through ompl::tools::Benchmark, in OMPL's log format
/// (ompl_benchmark_statistics.py turns the log into a Planner Arena database).
///
/// Run j of every planner solves query j: the mission of the first UAV of type landing (j even)
/// or takeoff (j odd) in episode j of `seed`, from step 0, around the static structure; queries
/// with j % 4 >= 2 also avoid the episode's NCEs, predicted at constant velocity from their
/// state after the first step (inflated as in the controller). No other UAVs. OMPL-free header.

#include "core/metrics.h"
#include "planners/ompl_config.h"

#include <cstdint>
#include <string>
#include <vector>

namespace vp::planners {

struct PlannerBenchmarkOptions {
  std::vector<std::string> planners = {"RRT", "SST", "KPIECE1", "EST", "PDST"};
  int queries = 20;          ///< runs per planner (one query each), > 0
  double time_s = 1.0;       ///< OMPL Benchmark's time limit per run, s, > 0
  std::uint64_t seed = 1;    ///< episodes the queries come from; run seeds derive from it
  std::string out;           ///< the log file (written atomically)
  OmplConfig config;         ///< planner settings (its `planner` field is ignored)
};

/// One planner's figures over its runs.
struct PlannerBenchmarkRow {
  std::string planner;
  int runs = 0;
  int solved = 0;                ///< exact solutions (approximate ones count as failures)
  int approximate = 0;
  core::DistributionStats time_s;           ///< all runs, s
  core::DistributionStats path_duration_s;  ///< solved runs, s
  core::DistributionStats clearance_m;      ///< solved runs: min surface gap along the path, m
  /// Solved / runs per query kind: landing, takeoff, landing+nce, takeoff+nce.
  std::vector<std::pair<int, int>> by_kind;
};

struct PlannerBenchmarkReport {
  std::vector<PlannerBenchmarkRow> rows;
  double wall_time_s = 0.0;
};

/// Runs the benchmark and writes options.out. Throws io::ConfigError for unknown planners or
/// non-positive counts and times, std::runtime_error if the log cannot be written.
PlannerBenchmarkReport RunPlannerBenchmark(const core::Model& model, const PlannerBenchmarkOptions& options);

/// The per-planner table: solved %, time p50/p95, path duration, clearance, solved by kind.
std::string FormatBenchmarkTable(const PlannerBenchmarkReport& report, const PlannerBenchmarkOptions& options);

}  // namespace vp::planners
