#pragma once
/// Mean and (population) variance of a stream, merged batch by batch with Chan, Golub and
/// LeVeque's pairwise update: the input normaliser's running statistics, the return scale of
/// reward normalisation, and federated averaging of the clients' normalisers all use this one
/// merge (and its inverse).

#include <vector>

namespace vp::io {

/// Moments of `count` samples of one scalar.
struct Moments {
  double mean = 0.0, var = 0.0, count = 0.0;
};

/// The moments of the union of the samples summarised by `a` and by `b`.
inline Moments MergeMoments(const Moments& a, const Moments& b) {
  if (b.count <= 0.0) return a;
  if (a.count <= 0.0) return b;
  const double total = a.count + b.count;
  const double delta = b.mean - a.mean;
  return {a.mean + delta * (b.count / total),
          (a.var * a.count + b.var * b.count + delta * delta * (a.count * b.count / total)) / total, total};
}

/// The moments of `whole`'s samples without `part`'s (MergeMoments solved for b): what a
/// client added to statistics it started from. Rounding can take a zero variance just below
/// zero: it is kept at 0. Empty if `part` holds all of `whole`.
inline Moments RemoveMoments(const Moments& whole, const Moments& part) {
  if (part.count <= 0.0) return whole;
  const double n = whole.count - part.count;
  if (n <= 0.0) return {};
  const double delta = (whole.mean - part.mean) * whole.count / n;
  const double var = (whole.var * whole.count - part.var * part.count - delta * delta * (part.count * n / whole.count)) / n;
  return {part.mean + delta, var > 0.0 ? var : 0.0, n};
}

/// The moments of a batch.
inline Moments BatchMoments(const std::vector<double>& x) {
  if (x.empty()) return {};
  double m = 0.0, v = 0.0;
  for (double a : x) m += a;
  m /= static_cast<double>(x.size());
  for (double a : x) v += (a - m) * (a - m);
  v /= static_cast<double>(x.size());
  return {m, v, static_cast<double>(x.size())};
}

}  // namespace vp::io
