#pragma once
/// Summary statistics of a run (paper Table II, Fig. 6): rates over UAV missions with 95 %
/// Wilson intervals, arrival-time distribution over successful missions, collision breakdown.

#include "core/runner.h"

#include <nlohmann/json_fwd.hpp>

#include <string>

namespace vp::core {

/// 95 % Wilson score interval of k successes in n trials.
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};
Interval WilsonInterval(std::int64_t k, std::int64_t n, double z = 1.959963984540054);

struct DistributionStats {
  std::int64_t count = 0;
  double mean = 0.0, std = 0.0, median = 0.0, p5 = 0.0, p95 = 0.0, min = 0.0, max = 0.0;
};
/// Percentiles by linear interpolation between order statistics; std is the sample std.
DistributionStats Describe(std::vector<double> values);

struct RunSummary {
  std::int64_t uav_missions = 0;
  std::int64_t successes = 0, collisions = 0, timeouts = 0;
  std::int64_t uav_uav = 0, uav_structure = 0, uav_nce = 0;
  std::int64_t boundary_violations = 0;  ///< exits from the airspace
  DistributionStats arrival_time_s;
  DistributionStats episode_reward;
  double min_clearance_m = 0.0;          ///< over all missions
};
RunSummary Summarise(const RunResult& run);

/// The summary.json object with the keys of SPEC section 7 (and more).
void WriteSummaryJson(const RunSummary& summary, const RunResult& run, nlohmann::json* out);

/// A short human-readable table of a summary.
std::string FormatSummaryTable(const RunSummary& summary, const RunResult& run,
                               const std::string& title);

/// Structure component breakdown of collisions: component name -> count.
void WriteStructureBreakdown(const Model& model, const RunResult& run, nlohmann::json* out);

}  // namespace vp::core
