#include "core/metrics.h"

#include "base/format.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace vp::core {

Interval WilsonInterval(std::int64_t k, std::int64_t n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = double(k) / double(n);
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

DistributionStats Describe(std::vector<double> v) {
  std::map<double, std::int64_t> counts;
  for (double x : v) ++counts[x];
  return Describe(counts);
}

DistributionStats Describe(const std::map<double, std::int64_t>& counts) {
  // Walks the distinct values in ascending order, each as often as it occurs: the additions
  // happen in the order of the sorted list, so the sums are the same bit for bit.
  DistributionStats s;
  for (const auto& [x, k] : counts) s.count += k;
  if (s.count == 0) return s;
  const std::int64_t n = s.count;
  // The i-th order statistic (0-based).
  auto at = [&counts](std::int64_t i) {
    for (const auto& [x, k] : counts) {
      if (i < k) return x;
      i -= k;
    }
    return counts.rbegin()->first;
  };
  auto quantile = [&](double q) {
    const double pos = q * (n - 1);
    const std::int64_t lo = static_cast<std::int64_t>(std::floor(pos));
    const std::int64_t hi = std::min(lo + 1, n - 1);
    const double v_lo = at(lo), v_hi = at(hi);
    return v_lo + (pos - lo) * (v_hi - v_lo);
  };
  double sum = 0.0;
  for (const auto& [x, k] : counts)
    for (std::int64_t j = 0; j < k; ++j) sum += x;
  s.mean = sum / n;
  double ss = 0.0;
  for (const auto& [x, k] : counts)
    for (std::int64_t j = 0; j < k; ++j) ss += (x - s.mean) * (x - s.mean);
  s.std = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  s.median = quantile(0.5);
  s.p5 = quantile(0.05);
  s.p95 = quantile(0.95);
  s.min = counts.begin()->first;
  s.max = counts.rbegin()->first;
  return s;
}

void SummaryAccumulator::AddMission(const MissionRecord& m) {
  RunSummary& s = counts_;
  s.min_clearance_m = std::min(s.min_clearance_m, m.min_clearance_m);
  ++s.uav_missions;
  s.boundary_violations += m.boundary_exits;
  ++missions_by_pad_[{m.type, m.pad, m.outcome}];
  switch (m.outcome) {
    case UavStatus::kSuccess:
      ++s.successes;
      ++arrivals_[m.arrival_time_s];
      break;
    case UavStatus::kCollided:
      ++s.collisions;
      s.uav_uav += m.collision == CollisionKind::kUav;
      s.uav_structure += m.collision == CollisionKind::kStructure;
      s.uav_nce += m.collision == CollisionKind::kNce;
      if (m.collision == CollisionKind::kStructure) ++structure_collisions_[m.partner];
      break;
    default:
      ++s.timeouts;  // an episode ends with no UAV still active
      break;
  }
}

void SummaryAccumulator::AddEpisodeReward(double reward) { ++episode_rewards_[reward]; }

RunSummary SummaryAccumulator::Summary() const {
  RunSummary s = counts_;
  s.arrival_time_s = Describe(arrivals_);
  s.episode_reward = Describe(episode_rewards_);
  return s;
}

RunSummary Summarise(const RunResult& run) {
  SummaryAccumulator acc;
  for (const MissionRecord& m : run.missions) acc.AddMission(m);
  for (double r : run.episode_rewards) acc.AddEpisodeReward(r);
  return acc.Summary();
}

namespace {

nlohmann::json Rate(std::int64_t k, std::int64_t n) {
  const Interval ci = WilsonInterval(k, n);
  return {{"count", k}, {"rate", n > 0 ? double(k) / n : 0.0}, {"ci95", {ci.lo, ci.hi}}};
}

nlohmann::json Dist(const DistributionStats& d) {
  return {{"count", d.count}, {"mean", d.mean}, {"std", d.std},   {"median", d.median},
          {"p5", d.p5},       {"p95", d.p95},   {"min", d.min},   {"max", d.max}};
}

}  // namespace

void WriteSummaryJson(const RunSummary& s, const RunResult& run, nlohmann::json* out) {
  const std::int64_t n = s.uav_missions;
  auto frac = [n](std::int64_t k) { return n > 0 ? double(k) / n : 0.0; };
  nlohmann::json& j = *out;
  j["uav_missions"] = n;
  j["success_rate"] = frac(s.successes);
  j["collision_rate"] = frac(s.collisions);
  j["timeout_rate"] = frac(s.timeouts);
  j["collision_breakdown"] = {{"uav_uav", frac(s.uav_uav)},
                              {"uav_structure", frac(s.uav_structure)},
                              {"uav_nce", frac(s.uav_nce)}};
  j["rates"] = {{"success", Rate(s.successes, n)},
                {"collision", Rate(s.collisions, n)},
                {"timeout", Rate(s.timeouts, n)},
                {"uav_uav", Rate(s.uav_uav, n)},
                {"uav_structure", Rate(s.uav_structure, n)},
                {"uav_nce", Rate(s.uav_nce, n)}};
  j["counts"] = {{"success", s.successes},     {"collision", s.collisions},
                 {"timeout", s.timeouts},      {"uav_uav", s.uav_uav},
                 {"uav_structure", s.uav_structure}, {"uav_nce", s.uav_nce}};
  j["boundary_violations"] = s.boundary_violations;
  j["arrival_time_s"] = Dist(s.arrival_time_s);
  j["episode_reward"] = Dist(s.episode_reward);
  j["min_clearance_m"] = s.min_clearance_m;
  j["non_finite_actions"] = run.non_finite_actions;
  j["limit_exceeded_uav_steps"] = run.limit_exceeded_steps;
  j["env_steps"] = run.env_steps;
  j["wall_time_s"] = run.wall_time_s;
  j["env_steps_per_s"] = run.wall_time_s > 0 ? run.env_steps / run.wall_time_s : 0.0;
  j["sim_only_env_steps_per_s"] = run.sim_time_s > 0 ? run.env_steps / run.sim_time_s : 0.0;
  j["controller_time_s"] = run.controller_time_s;
}

void WriteStructureBreakdown(const Model& model, const SummaryAccumulator& summary,
                             nlohmann::json* out) {
  std::map<std::string, std::int64_t> counts;
  for (const auto& [component, k] : summary.structure_collisions()) {
    counts[model.structure().components()[component].name] += k;
  }
  *out = nlohmann::json::object();
  for (const auto& [name, k] : counts) (*out)[name] = k;
}

void WriteStructureBreakdown(const Model& model, const RunResult& run, nlohmann::json* out) {
  SummaryAccumulator acc;
  for (const MissionRecord& m : run.missions) acc.AddMission(m);
  WriteStructureBreakdown(model, acc, out);
}

void WritePadBreakdown(const Model& model, const SummaryAccumulator& summary, nlohmann::json* out) {
  *out = nlohmann::json::object();
  for (const auto& [key, k] : summary.missions_by_pad()) {
    const auto& [type, pad, outcome] = key;
    const geometry::VertiportStructure& structure = model.structure();
    const std::string name = pad >= 0 ? structure.components()[structure.pads()[pad].component].name : "none";
    nlohmann::json& cell = (*out)[std::string(ToString(type)) + ":" + name];
    if (cell.is_null()) cell = {{"success", 0}, {"collision", 0}, {"timeout", 0}};
    const char* column = outcome == UavStatus::kSuccess    ? "success"
                         : outcome == UavStatus::kCollided ? "collision"
                                                           : "timeout";
    cell[column] = cell[column].get<std::int64_t>() + k;
  }
}

void WritePadBreakdown(const Model& model, const RunResult& run, nlohmann::json* out) {
  SummaryAccumulator acc;
  for (const MissionRecord& m : run.missions) acc.AddMission(m);
  WritePadBreakdown(model, acc, out);
}

std::string FormatSummaryTable(const RunSummary& s, const RunResult& run,
                               const std::string& title) {
  const std::int64_t n = s.uav_missions;
  std::string out = title + "\n";
  auto row = [&](const char* name, std::int64_t k) {
    const Interval ci = WilsonInterval(k, n);
    out += io::Format("  %-16s %6.1f %%  [%5.1f, %5.1f]  (%lld / %lld)\n", name,
                  n ? 100.0 * k / n : 0.0, 100.0 * ci.lo, 100.0 * ci.hi, (long long)k,
                  (long long)n);
  };
  out += "  outcome          rate     95 % Wilson     missions\n";
  row("success", s.successes);
  row("collision", s.collisions);
  row("  uav-uav", s.uav_uav);
  row("  uav-structure", s.uav_structure);
  row("  uav-nce", s.uav_nce);
  row("timeout", s.timeouts);
  const DistributionStats& a = s.arrival_time_s;
  out += io::Format("  arrival time     %.2f +/- %.2f s, median %.2f s, p5 %.2f s, p95 %.2f s\n",
                a.mean, a.std, a.median, a.p5, a.p95);
  out += io::Format("  boundary exits   %lld    non-finite actions %lld    min clearance %.3f m\n",
                (long long)s.boundary_violations, (long long)run.non_finite_actions,
                s.min_clearance_m);
  out += io::Format("  %lld env steps in %.2f s: %.0f env steps/s (simulator alone %.0f/s)\n",
                (long long)run.env_steps, run.wall_time_s,
                run.wall_time_s > 0 ? run.env_steps / run.wall_time_s : 0.0,
                run.sim_time_s > 0 ? run.env_steps / run.sim_time_s : 0.0);
  return out;
}

}  // namespace vp::core
