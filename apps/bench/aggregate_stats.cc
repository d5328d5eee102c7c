#include "apps/bench/aggregate_stats.h"

#include "apps/bench/paired_stats.h"
#include "base/rng.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vp::bench {
namespace {

// One stratified resample: within each task, as many runs as it has, drawn with replacement.
TaskScores Resample(const TaskScores& scores, core::Rng* rng) {
  TaskScores out(scores.size());
  for (std::size_t t = 0; t < scores.size(); ++t) {
    const auto n = static_cast<std::uint32_t>(scores[t].size());
    out[t].reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) out[t].push_back(scores[t][rng->Below(n)]);
  }
  return out;
}

IntervalEstimate Percentiles(double point, std::vector<double> stats) {
  IntervalEstimate e;
  e.point = point;
  e.resamples = static_cast<int>(stats.size());
  if (stats.empty()) {
    e.lo = e.hi = point;
    return e;
  }
  std::sort(stats.begin(), stats.end());
  e.lo = QuantileOfSorted(stats, 0.025);
  e.hi = QuantileOfSorted(stats, 0.975);
  return e;
}

void CheckScores(const TaskScores& scores, const char* what) {
  if (scores.empty()) throw std::invalid_argument(std::string(what) + ": no tasks");
  for (const auto& task : scores) {
    if (task.empty()) throw std::invalid_argument(std::string(what) + ": a task without runs");
  }
}

}  // namespace

double TrimmedMean(std::vector<double> values, double proportion) {
  if (values.empty()) throw std::invalid_argument("TrimmedMean: no values");
  const std::size_t n = values.size();
  const auto cut = static_cast<std::size_t>(proportion * double(n));  // int(): truncation
  if (2 * cut >= n) throw std::invalid_argument("TrimmedMean: proportion too big");
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (std::size_t i = cut; i < n - cut; ++i) sum += values[i];
  return sum / double(n - 2 * cut);
}

double InterquartileMean(const TaskScores& scores) {
  CheckScores(scores, "InterquartileMean");
  std::vector<double> all;
  for (const auto& task : scores) all.insert(all.end(), task.begin(), task.end());
  return TrimmedMean(std::move(all), 0.25);
}

double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y) {
  CheckScores(x, "ProbabilityOfImprovement");
  CheckScores(y, "ProbabilityOfImprovement");
  if (x.size() != y.size()) throw std::invalid_argument("ProbabilityOfImprovement: different tasks");
  double total = 0.0;
  for (std::size_t t = 0; t < x.size(); ++t) {
    // U = #{(i, j): x_i > y_j} + #{x_i = y_j} / 2 (counted in halves to stay an integer).
    std::int64_t halves = 0;
    for (const double xi : x[t]) {
      for (const double yj : y[t]) halves += xi > yj ? 2 : xi == yj ? 1 : 0;
    }
    total += double(halves) / (2.0 * double(x[t].size()) * double(y[t].size()));
  }
  return total / double(x.size());
}

IntervalEstimate InterquartileMeanInterval(const TaskScores& scores, int resamples, std::uint64_t seed) {
  const double point = InterquartileMean(scores);
  core::Rng rng(seed);
  std::vector<double> stats;
  stats.reserve(static_cast<std::size_t>(std::max(resamples, 0)));
  for (int k = 0; k < resamples; ++k) stats.push_back(InterquartileMean(Resample(scores, &rng)));
  return Percentiles(point, std::move(stats));
}

IntervalEstimate ProbabilityOfImprovementInterval(const TaskScores& x, const TaskScores& y, int resamples,
                                                  std::uint64_t seed) {
  const double point = ProbabilityOfImprovement(x, y);
  core::Rng rng(seed);
  std::vector<double> stats;
  stats.reserve(static_cast<std::size_t>(std::max(resamples, 0)));
  for (int k = 0; k < resamples; ++k) {
    const TaskScores rx = Resample(x, &rng);
    const TaskScores ry = Resample(y, &rng);
    stats.push_back(ProbabilityOfImprovement(rx, ry));
  }
  return Percentiles(point, std::move(stats));
}

}  // namespace vp::bench
