#pragma once
/// Summary statistics of a run (paper Table II, Fig. 6): rates over UAV missions with 95 %
/// Wilson intervals, arrival-time distribution over successful missions, collision breakdown.

#include "core/runner.h"

#include <nlohmann/json_fwd.hpp>

#include <map>
#include <tuple>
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
/// The same from each distinct value and how often it occurs (the same numbers, bit for bit,
/// as Describe() of the expanded list).
DistributionStats Describe(const std::map<double, std::int64_t>& value_counts);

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

/// Builds a RunSummary mission by mission, so a run need not keep its mission records: the
/// memory held is one entry per distinct arrival time (a multiple of dt, so at most the horizon)
/// and per distinct episode reward (sums of the reward terms), not per mission.
class SummaryAccumulator {
 public:
  SummaryAccumulator() { counts_.min_clearance_m = 1e9; }  // as Summarise() of no mission
  void AddMission(const MissionRecord& m);
  void AddEpisodeReward(double reward);
  RunSummary Summary() const;
  /// Structure collisions per component index.
  const std::map<int, std::int64_t>& structure_collisions() const { return structure_collisions_; }
  /// Missions per (type, pad index, outcome): which pads a controller fails at.
  using PadKey = std::tuple<MissionType, int, UavStatus>;
  const std::map<PadKey, std::int64_t>& missions_by_pad() const { return missions_by_pad_; }

 private:
  RunSummary counts_;
  std::map<double, std::int64_t> arrivals_, episode_rewards_;
  std::map<int, std::int64_t> structure_collisions_;
  std::map<PadKey, std::int64_t> missions_by_pad_;
};

/// The summary.json object with the keys of SPEC section 7 (and more).
void WriteSummaryJson(const RunSummary& summary, const RunResult& run, nlohmann::json* out);

/// A short human-readable table of a summary.
std::string FormatSummaryTable(const RunSummary& summary, const RunResult& run,
                               const std::string& title);

/// Structure component breakdown of collisions: component name -> count.
void WriteStructureBreakdown(const Model& model, const RunResult& run, nlohmann::json* out);
void WriteStructureBreakdown(const Model& model, const SummaryAccumulator& summary,
                             nlohmann::json* out);

/// Outcomes per mission type and pad: "landing:pad_upper_px" -> {success, collision, timeout}.
/// The upper and lower pads ask for different approaches (SPEC section 2), so a rate over all
/// missions can hide a pad a controller never reaches.
void WritePadBreakdown(const Model& model, const RunResult& run, nlohmann::json* out);
void WritePadBreakdown(const Model& model, const SummaryAccumulator& summary, nlohmann::json* out);

}  // namespace vp::core
