#pragma once
/// Paired comparison of two controllers that flew the same missions: McNemar's exact test on
/// the discordant missions and a bootstrap interval of the success difference that resamples
/// whole episodes (the missions of one episode share NCEs and neighbours, so they are not
/// independent).

#include <cstdint>
#include <vector>

namespace vp::bench {

/// Two-sided exact McNemar p-value: with b missions where only A succeeded and c where only B
/// did, 2 * P(X <= min(b, c)) for X ~ Binomial(b + c, 1/2), capped at 1; 1 when b + c = 0.
double McNemarExactP(std::int64_t b, std::int64_t c);

/// The q-quantile of sorted values (not empty), linear between order statistics (numpy's
/// default, as core::Describe): the bench's percentile intervals.
double QuantileOfSorted(const std::vector<double>& sorted, double q);

struct PairedComparison {
  std::int64_t missions = 0;
  std::int64_t episodes = 0;
  std::int64_t both = 0, only_a = 0, only_b = 0, neither = 0;  ///< success counts
  double difference = 0.0;  ///< success rate of A minus that of B
  double p_value = 1.0;     ///< McNemarExactP(only_a, only_b)
  double ci_lo = 0.0, ci_hi = 0.0;  ///< 95 % percentile bootstrap interval of the difference
  int replicates = 0;
};

/// `a` and `b` are success flags per mission, `episode` the episode of each mission (same
/// length, missions of an episode contiguous). The bootstrap draws `replicates` resamples of
/// the episodes with a generator seeded by `seed`.
PairedComparison ComparePaired(const std::vector<bool>& a, const std::vector<bool>& b,
                               const std::vector<std::int64_t>& episode, int replicates,
                               std::uint64_t seed);

/// The same for success fractions per mission (a multi-seed row: the fraction of its runs that
/// succeeded on the mission; 0 or 1 for an ordinary row): `difference` is the mean fraction of A
/// minus that of B and its bootstrap interval resamples episodes as ComparePaired does. The
/// success counts and p_value are not defined and stay 0 and 1.
PairedComparison ComparePairedFractions(const std::vector<double>& a, const std::vector<double>& b,
                                        const std::vector<std::int64_t>& episode, int replicates,
                                        std::uint64_t seed);

}  // namespace vp::bench
