#pragma once
/// Statistics of controllers over training seeds (Agarwal et al. 2021, "Deep reinforcement
/// learning at the edge of the statistical precipice", as their rliable library computes them):
/// a run is one training seed flown on one cell (the task), its score its success rate there.
///
///   IQM         the interquartile mean of all runs of all tasks: scipy's trim_mean with 25 %
///               cut from each end, where the cut is int(0.25 n) scores (so n = 1..3 keep every
///               score, n = 5 keeps the middle 3, n = 6 the middle 4).
///   P(X > Y)    per task, the Mann-Whitney U of X's runs against Y's over (n m): pairs where X
///               scores higher count 1, ties 1/2; averaged over the tasks.
///   intervals   95 % percentile intervals (linear interpolation between order statistics) of a
///               stratified bootstrap: each resample draws, within every task, as many runs as
///               it has, with replacement (for P(X > Y), X's and Y's runs independently).

#include <cstdint>
#include <vector>

namespace vp::bench {

/// Scores per task, each a list of runs: scores[task][run].
using TaskScores = std::vector<std::vector<double>>;

/// scipy.stats.trim_mean(values, proportion): the mean of the sorted values with
/// int(proportion * n) cut from each end. `values` non-empty, proportion in [0, 0.5).
double TrimmedMean(std::vector<double> values, double proportion);

/// The IQM of every run of every task (rliable's aggregate_iqm).
double InterquartileMean(const TaskScores& scores);

/// P(X > Y) (rliable's probability_of_improvement), X and Y with the same tasks.
double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y);

/// A point estimate and its bootstrap interval.
struct IntervalEstimate {
  double point = 0.0;
  double lo = 0.0, hi = 0.0;  ///< 95 % percentile interval
  int resamples = 0;
};

/// The IQM and its stratified bootstrap interval (`resamples` draws from a generator seeded by
/// `seed`: the same seed, the same interval).
IntervalEstimate InterquartileMeanInterval(const TaskScores& scores, int resamples, std::uint64_t seed);

/// P(X > Y) and its interval, X's and Y's runs resampled independently within each task.
IntervalEstimate ProbabilityOfImprovementInterval(const TaskScores& x, const TaskScores& y, int resamples,
                                                  std::uint64_t seed);

}  // namespace vp::bench
