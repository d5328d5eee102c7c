#pragma once
/// Deterministic random numbers with an exactly specified output on every platform.
/// std:: distributions are implementation-defined, so the same seed could give other
/// episodes with another standard library; these never do.

#include <cmath>
#include <cstdint>

namespace vp::core {

/// SplitMix64 step: the standard way to derive well-mixed seeds from small integers.
inline std::uint64_t SplitMix64(std::uint64_t* x) {
  std::uint64_t z = (*x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Mixes a seed with stream identifiers (episode index, purpose) into one 64-bit seed.
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  std::uint64_t x = seed;
  std::uint64_t s = SplitMix64(&x);
  x = s ^ (a * 0xD1B54A32D192ED03ULL);
  s = SplitMix64(&x);
  x = s ^ (b * 0x8CB92BA72F3D8DD7ULL);
  return SplitMix64(&x);
}

/// xoshiro256** (Blackman and Vigna): small, fast, 2^256 - 1 period.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { Seed(seed); }

  void Seed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : s_) w = SplitMix64(&x);
  }

  std::uint64_t NextU64() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return double(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < 2^-32 for small n).
  std::uint32_t Below(std::uint32_t n) {
    return static_cast<std::uint32_t>(((NextU64() >> 32) * std::uint64_t(n)) >> 32);
  }
  /// Standard normal (Box-Muller, one value per call).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  /// Fisher-Yates shuffle of a random-access range.
  template <typename It>
  void Shuffle(It first, It last) {
    const auto n = last - first;
    for (auto i = n - 1; i > 0; --i) {
      const auto j = Below(static_cast<std::uint32_t>(i + 1));
      std::swap(first[i], first[j]);
    }
  }

  /// Raw state, for checkpoints.
  const std::uint64_t* state() const { return s_; }
  void set_state(const std::uint64_t* s) {
    for (int i = 0; i < 4; ++i) s_[i] = s[i];
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace vp::core
