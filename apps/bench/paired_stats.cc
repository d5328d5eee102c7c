#include "apps/bench/paired_stats.h"

#include "base/rng.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace vp::bench {

double McNemarExactP(std::int64_t b, std::int64_t c) {
  const std::int64_t n = b + c;
  if (n == 0) return 1.0;
  const std::int64_t k = std::min(b, c);
  double sum = 0.0;
  if (n <= 8000) {
    // Binomial coefficients by their recurrence in long double (exact integers while they fit
    // in 64 bits, C(8000, 4000) < 1e2410 within range), scaled by 2^-n at the end.
    long double term = 1.0L, total = 0.0L;
    for (std::int64_t i = 0; i <= k; ++i) {
      total += term;
      term = term * static_cast<long double>(n - i) / static_cast<long double>(i + 1);
    }
    sum = static_cast<double>(std::ldexp(total, -static_cast<int>(n)));
  } else {
    // Larger tables: the terms in log space.
    const double log_half_n = -double(n) * std::log(2.0);
    for (std::int64_t i = 0; i <= k; ++i) {
      sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(double(n - i) + 1.0) +
                      log_half_n);
    }
  }
  return std::min(1.0, 2.0 * sum);
}

namespace {

// The 95 % percentile interval of the bootstrap statistics into *r.
void SetPercentileInterval(int replicates, std::vector<double> stats, PairedComparison* r) {
  r->replicates = replicates;
  if (stats.empty()) return;
  std::sort(stats.begin(), stats.end());
  r->ci_lo = QuantileOfSorted(stats, 0.025);
  r->ci_hi = QuantileOfSorted(stats, 0.975);
}

}  // namespace

double QuantileOfSorted(const std::vector<double>& sorted, double q) {
  const double pos = q * double(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - double(lo)) * (sorted[hi] - sorted[lo]);
}

PairedComparison ComparePaired(const std::vector<bool>& a, const std::vector<bool>& b,
                               const std::vector<std::int64_t>& episode, int replicates,
                               std::uint64_t seed) {
  assert(a.size() == b.size() && a.size() == episode.size());
  PairedComparison r;
  r.missions = static_cast<std::int64_t>(a.size());
  // Per episode: missions and the sum of (success A - success B).
  std::vector<std::int64_t> missions, diff;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i == 0 || episode[i] != episode[i - 1]) {
      missions.push_back(0);
      diff.push_back(0);
    }
    ++missions.back();
    diff.back() += int(a[i]) - int(b[i]);
    if (a[i] && b[i]) ++r.both;
    else if (a[i]) ++r.only_a;
    else if (b[i]) ++r.only_b;
    else ++r.neither;
  }
  r.episodes = static_cast<std::int64_t>(missions.size());
  if (r.missions == 0) return r;
  r.difference = double(r.only_a - r.only_b) / double(r.missions);
  r.p_value = McNemarExactP(r.only_a, r.only_b);

  core::Rng rng(seed);
  std::vector<double> stats;
  stats.reserve(replicates);
  const auto e = static_cast<std::uint32_t>(r.episodes);
  for (int k = 0; k < replicates; ++k) {
    std::int64_t m = 0, d = 0;
    for (std::uint32_t i = 0; i < e; ++i) {
      const std::uint32_t pick = rng.Below(e);
      m += missions[pick];
      d += diff[pick];
    }
    stats.push_back(double(d) / double(m));
  }
  SetPercentileInterval(replicates, std::move(stats), &r);
  return r;
}

PairedComparison ComparePairedFractions(const std::vector<double>& a, const std::vector<double>& b,
                                        const std::vector<std::int64_t>& episode, int replicates,
                                        std::uint64_t seed) {
  assert(a.size() == b.size() && a.size() == episode.size());
  PairedComparison r;
  r.missions = static_cast<std::int64_t>(a.size());
  std::vector<std::int64_t> missions;
  std::vector<double> diff;
  double total = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i == 0 || episode[i] != episode[i - 1]) {
      missions.push_back(0);
      diff.push_back(0.0);
    }
    ++missions.back();
    diff.back() += a[i] - b[i];
    total += a[i] - b[i];
  }
  r.episodes = static_cast<std::int64_t>(missions.size());
  if (r.missions == 0) return r;
  r.difference = total / double(r.missions);
  core::Rng rng(seed);
  std::vector<double> stats;
  stats.reserve(replicates);
  const auto e = static_cast<std::uint32_t>(r.episodes);
  for (int k = 0; k < replicates; ++k) {
    std::int64_t m = 0;
    double d = 0.0;
    for (std::uint32_t i = 0; i < e; ++i) {
      const std::uint32_t pick = rng.Below(e);
      m += missions[pick];
      d += diff[pick];
    }
    stats.push_back(d / double(m));
  }
  SetPercentileInterval(replicates, std::move(stats), &r);
  return r;
}

}  // namespace vp::bench
