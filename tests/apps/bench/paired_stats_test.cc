#include "apps/bench/paired_stats.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace vp::bench {
namespace {

// Exact binomial tail with integer binomial coefficients (n <= 60 fits in 64 bits).
double BruteForceMcNemar(std::int64_t b, std::int64_t c) {
  const std::int64_t n = b + c;
  if (n == 0) return 1.0;
  unsigned long long coef = 1, sum = 0;
  for (std::int64_t i = 0; i <= std::min(b, c); ++i) {
    sum += coef;
    coef = coef * (n - i) / (i + 1);
  }
  const double p = 2.0 * double(sum) / double(1ULL << n);
  return p < 1.0 ? p : 1.0;
}

TEST(McNemarTest, SmallTablesByHand) {
  // b = 1, c = 9: 2 * (C(10,0) + C(10,1)) / 2^10 = 22 / 1024.
  EXPECT_DOUBLE_EQ(McNemarExactP(1, 9), 22.0 / 1024.0);
  EXPECT_DOUBLE_EQ(McNemarExactP(9, 1), 22.0 / 1024.0);
  // b = 2, c = 8: 2 * (1 + 10 + 45) / 1024.
  EXPECT_DOUBLE_EQ(McNemarExactP(2, 8), 112.0 / 1024.0);
  // b = 0, c = 5: 2 / 32.
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 5), 0.0625);
  // Balanced tables cap at 1; no discordant pairs is no evidence.
  EXPECT_DOUBLE_EQ(McNemarExactP(3, 3), 1.0);
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 0), 1.0);
}

TEST(McNemarTest, MatchesIntegerBinomialsUpTo60) {
  for (int b = 0; b <= 30; ++b) {
    for (int c = 0; c <= 30; ++c) {
      EXPECT_NEAR(McNemarExactP(b, c), BruteForceMcNemar(b, c), 1e-12 * BruteForceMcNemar(b, c) + 1e-300)
          << "b=" << b << " c=" << c;
    }
  }
}

TEST(McNemarTest, LargeTablesStayFinite) {
  const double p = McNemarExactP(400, 600);
  EXPECT_GT(p, 0.0);
  EXPECT_LT(p, 1e-9);
  EXPECT_DOUBLE_EQ(McNemarExactP(2000, 2000), 1.0);
  // Either side of the switch to log space (n = 8000) the two ways agree.
  const double exact = McNemarExactP(3900, 4100), logspace = McNemarExactP(3900, 4101);
  EXPECT_GT(exact, logspace);
  // Python math.comb: 0.0260826342881 and 0.0253503698999.
  EXPECT_NEAR(exact, 0.0260826342881, 1e-12);
  EXPECT_NEAR(logspace, 0.0253503698999, 1e-9);
}

// Missions of 10 episodes x 3 UAVs; A succeeds everywhere, B fails the first UAV of every
// other episode.
struct Table {
  std::vector<bool> a, b;
  std::vector<std::int64_t> episode;
};
Table MakeTable() {
  Table t;
  for (int e = 0; e < 10; ++e) {
    for (int u = 0; u < 3; ++u) {
      t.a.push_back(true);
      t.b.push_back(!(u == 0 && e % 2 == 0));
      t.episode.push_back(e);
    }
  }
  return t;
}

TEST(PairedComparisonTest, CountsAndDifference) {
  const Table t = MakeTable();
  const PairedComparison r = ComparePaired(t.a, t.b, t.episode, 500, 7);
  EXPECT_EQ(r.missions, 30);
  EXPECT_EQ(r.episodes, 10);
  EXPECT_EQ(r.both, 25);
  EXPECT_EQ(r.only_a, 5);
  EXPECT_EQ(r.only_b, 0);
  EXPECT_EQ(r.neither, 0);
  EXPECT_DOUBLE_EQ(r.difference, 5.0 / 30.0);
  EXPECT_DOUBLE_EQ(r.p_value, 0.0625);
  EXPECT_EQ(r.replicates, 500);
  EXPECT_LE(r.ci_lo, r.difference);
  EXPECT_GE(r.ci_hi, r.difference);
  // Resampling whole episodes: each episode contributes 0 or 1 of 3 missions, so the
  // difference lies in [0, 1/3].
  EXPECT_GE(r.ci_lo, 0.0);
  EXPECT_LE(r.ci_hi, 1.0 / 3.0);
  EXPECT_LT(r.ci_lo, r.ci_hi);
}

TEST(PairedComparisonTest, SeededAndIdenticalControllersGiveAZeroInterval) {
  const Table t = MakeTable();
  const PairedComparison x = ComparePaired(t.a, t.b, t.episode, 500, 7);
  const PairedComparison y = ComparePaired(t.a, t.b, t.episode, 500, 7);
  EXPECT_EQ(x.ci_lo, y.ci_lo);
  EXPECT_EQ(x.ci_hi, y.ci_hi);
  const PairedComparison same = ComparePaired(t.a, t.a, t.episode, 200, 1);
  EXPECT_EQ(same.ci_lo, 0.0);
  EXPECT_EQ(same.ci_hi, 0.0);
  EXPECT_EQ(same.p_value, 1.0);
}

}  // namespace
}  // namespace vp::bench
