#include "apps/bench/aggregate_stats.h"

#include "apps/bench/paired_stats.h"

#include <gtest/gtest.h>

#include <vector>

namespace vp::bench {
namespace {

// scipy.stats.trim_mean(v, 0.25) by hand: int(0.25 n) scores cut from each end of the sorted v.
TEST(AggregateStatsTest, TrimmedMeanCutsIntOfTheProportionFromEachEnd) {
  EXPECT_DOUBLE_EQ(TrimmedMean({4, 1, 3, 2}, 0.25), 2.5);         // n = 4: cut 1, mean(2, 3)
  EXPECT_DOUBLE_EQ(TrimmedMean({5, 1, 3}, 0.25), 3.0);            // n = 3: int(0.75) = 0, all kept
  EXPECT_DOUBLE_EQ(TrimmedMean({0.7}, 0.25), 0.7);                // n = 1
  EXPECT_DOUBLE_EQ(TrimmedMean({0.2, 0.6}, 0.25), 0.4);           // n = 2: int(0.5) = 0
  EXPECT_DOUBLE_EQ(TrimmedMean({10, 1, 2, 3, 100}, 0.25), 5.0);   // n = 5: int(1.25) = 1, mean(2, 3, 10)
  EXPECT_DOUBLE_EQ(TrimmedMean({6, 5, 4, 3, 2, 1}, 0.25), 3.5);   // n = 6: int(1.5) = 1, mean(2..5)
  EXPECT_DOUBLE_EQ(TrimmedMean({9, 0, 1, 9, 2, 0, 3}, 0.25), 3.0);  // n = 7: cut 1, mean(0, 1, 2, 3, 9)
  EXPECT_DOUBLE_EQ(TrimmedMean({1, 2, 3, 4, 5, 6, 7, 8}, 0.25), 4.5);  // n = 8: cut 2, mean(3..6)
  EXPECT_DOUBLE_EQ(TrimmedMean({1, 2, 3, 4, 5, 6, 7, 8, 9}, 0.1), 5.0);  // int(0.9) = 0
  EXPECT_THROW(TrimmedMean({}, 0.25), std::invalid_argument);
}

TEST(AggregateStatsTest, InterquartileMeanPoolsTheRunsOfEveryTask) {
  // Two tasks of two runs: [0.1, 0.3, 0.5, 0.9] -> mean(0.3, 0.5).
  EXPECT_DOUBLE_EQ(InterquartileMean({{0.9, 0.1}, {0.5, 0.3}}), 0.4);
  // One task of five seeds: the outliers 0.0 and 1.0 are cut.
  EXPECT_DOUBLE_EQ(InterquartileMean({{0.0, 0.8, 0.9, 0.85, 1.0}}), 0.85);
}

TEST(AggregateStatsTest, ProbabilityOfImprovementCountsTiesAsHalf) {
  // x = {0.9, 0.8}, y = {0.7, 0.8}: 0.9 > 0.7, 0.9 > 0.8, 0.8 > 0.7, 0.8 = 0.8 (1/2): 3.5 / 4.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{0.9, 0.8}}, {{0.7, 0.8}}), 0.875);
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{0.7, 0.8}}, {{0.9, 0.8}}), 0.125);
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{0.5, 0.6, 0.7}}, {{0.5, 0.6, 0.7}}), 0.5);
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{1.0, 1.0}}, {{0.0, 0.5, 0.9}}), 1.0);
  // Different run counts: x = {1}, y = {0, 1, 1}: 1 + 1/2 + 1/2 over 3.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{1.0}}, {{0.0, 1.0, 1.0}}), 2.0 / 3.0);
  // Averaged over tasks (rliable): (0.875 + 2/3) / 2.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{0.9, 0.8}, {1.0}}, {{0.7, 0.8}, {0.0, 1.0, 1.0}}),
                   (0.875 + 2.0 / 3.0) / 2.0);
  EXPECT_THROW(ProbabilityOfImprovement({{0.5}}, {{0.5}, {0.5}}), std::invalid_argument);
  EXPECT_THROW(ProbabilityOfImprovement({{}}, {{0.5}}), std::invalid_argument);
}

TEST(AggregateStatsTest, BootstrapIntervalsHoldThePointAndRepeatForASeed) {
  const TaskScores x = {{0.82, 0.91, 0.88, 0.79, 0.95, 0.86}};
  const TaskScores y = {{0.80, 0.84, 0.83, 0.90, 0.78, 0.81}};
  const IntervalEstimate iqm = InterquartileMeanInterval(x, 2000, 7);
  EXPECT_DOUBLE_EQ(iqm.point, InterquartileMean(x));
  EXPECT_EQ(iqm.resamples, 2000);
  EXPECT_LE(iqm.lo, iqm.point);
  EXPECT_GE(iqm.hi, iqm.point);
  EXPECT_LT(iqm.lo, iqm.hi);
  EXPECT_GE(iqm.lo, 0.79);  // a resample's IQM lies within the runs' range
  EXPECT_LE(iqm.hi, 0.95);
  const IntervalEstimate again = InterquartileMeanInterval(x, 2000, 7);
  EXPECT_EQ(again.lo, iqm.lo);
  EXPECT_EQ(again.hi, iqm.hi);
  const IntervalEstimate other = InterquartileMeanInterval(x, 2000, 8);
  EXPECT_TRUE(other.lo != iqm.lo || other.hi != iqm.hi);

  const IntervalEstimate p = ProbabilityOfImprovementInterval(x, y, 2000, 11);
  EXPECT_DOUBLE_EQ(p.point, ProbabilityOfImprovement(x, y));
  EXPECT_LE(p.lo, p.point);
  EXPECT_GE(p.hi, p.point);
  EXPECT_GE(p.lo, 0.0);
  EXPECT_LE(p.hi, 1.0);
  const IntervalEstimate p_again = ProbabilityOfImprovementInterval(x, y, 2000, 11);
  EXPECT_EQ(p_again.lo, p.lo);
  EXPECT_EQ(p_again.hi, p.hi);

  // Runs that all agree: every resample gives the point.
  const IntervalEstimate flat = InterquartileMeanInterval({{0.5, 0.5, 0.5}}, 500, 1);
  EXPECT_EQ(flat.lo, 0.5);
  EXPECT_EQ(flat.hi, 0.5);
  const IntervalEstimate sure = ProbabilityOfImprovementInterval({{1.0, 0.9}}, {{0.1, 0.2, 0.3}}, 500, 1);
  EXPECT_EQ(sure.point, 1.0);
  EXPECT_EQ(sure.lo, 1.0);
  EXPECT_EQ(sure.hi, 1.0);
  // No resamples: the interval is the point.
  const IntervalEstimate none = InterquartileMeanInterval(x, 0, 1);
  EXPECT_EQ(none.resamples, 0);
  EXPECT_EQ(none.lo, none.point);
}

// Success fractions of 0 and 1 give ComparePaired's difference and interval exactly.
TEST(AggregateStatsTest, FractionsOfOneRunAreThePairedComparison) {
  std::vector<bool> a, b;
  std::vector<double> fa, fb, half;
  std::vector<std::int64_t> episode;
  for (int e = 0; e < 12; ++e) {
    for (int u = 0; u < 3; ++u) {
      a.push_back((e + u) % 4 != 0);
      b.push_back((e * u) % 3 != 1);
      fa.push_back(a.back() ? 1.0 : 0.0);
      fb.push_back(b.back() ? 1.0 : 0.0);
      half.push_back(0.5);
      episode.push_back(e);
    }
  }
  const PairedComparison r = ComparePaired(a, b, episode, 1000, 5);
  const PairedComparison f = ComparePairedFractions(fa, fb, episode, 1000, 5);
  EXPECT_EQ(f.missions, r.missions);
  EXPECT_EQ(f.episodes, r.episodes);
  EXPECT_DOUBLE_EQ(f.difference, r.difference);
  EXPECT_DOUBLE_EQ(f.ci_lo, r.ci_lo);
  EXPECT_DOUBLE_EQ(f.ci_hi, r.ci_hi);
  // Two seeds that each succeed half the time against one that always does: -0.5, exactly.
  const PairedComparison h = ComparePairedFractions(half, std::vector<double>(half.size(), 1.0), episode, 200, 5);
  EXPECT_DOUBLE_EQ(h.difference, -0.5);
  EXPECT_DOUBLE_EQ(h.ci_lo, -0.5);
  EXPECT_DOUBLE_EQ(h.ci_hi, -0.5);
}

}  // namespace
}  // namespace vp::bench
