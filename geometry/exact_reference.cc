#include "geometry/exact_reference.h"

#include <CGAL/Mpzf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace vp::geometry {
namespace {

// Every double is a dyadic rational, and everything below is built from the inputs with +, -
// and * only, so CGAL::Mpzf (CGAL's exact multiprecision float, no division) holds every
// intermediate value exactly. Square roots are never formed: a comparison of the algebraic
// distance with a rational is reduced, by isolating roots and squaring with sign care, to the
// signs of polynomials in the inputs. The double result is then located exactly between
// consecutive doubles by such comparisons, which makes it the correctly rounded value.
using Exact = CGAL::Mpzf;

int Sign(const Exact& x) { return static_cast<int>(x.sign()); }
Exact Abs(const Exact& x) { return Sign(x) < 0 ? -x : x; }
Exact Square(const Exact& x) { return x * x; }

/// sign(x - y) for x, y >= 0 given as their squares.
int SignOfRootDifference(const Exact& x2, const Exact& y2) { return Sign(x2 - y2); }

/// A point against a cylinder, in exact terms. With d = p - c, the axis w as given,
/// W = w·w and s = sqrt(W) (never formed):
///   A = d·w,  axial offset along the exactly normalised axis  a = A / s;
///   Q = (d·d) W - A^2,  radial offset  rho = sqrt(Q) / s.
/// Each Sign*(t) below returns sign(quantity - t) exactly, for any exact t.
class PointCylinderTerms {
 public:
  PointCylinderTerms(const Vec3& p, const Cylinder& cylinder)
      : h_(Exact(cylinder.length) * Exact(0.5)), r_(cylinder.radius) {
    Exact dd(0), dw(0), ww(0);
    for (int i = 0; i < 3; ++i) {
      const Exact d = Exact(p[i]) - Exact(cylinder.center[i]);
      const Exact w(cylinder.axis[i]);
      dd = dd + d * d;
      dw = dw + d * w;
      ww = ww + w * w;
    }
    W_ = ww;
    abs_A_ = Abs(dw);
    A2_ = Square(dw);
    Q_ = dd * ww - A2_;
    // Region, decided exactly (boundary points count as inside).
    outside_axially_ = SignCap(Exact(0)) > 0;
    outside_radially_ = SignSide(Exact(0)) > 0;
    if (outside_axially_ && outside_radially_) {
      // t-independent parts of the rim comparison (see SignRim).
      rim_base_ = A2_ + Q_ + (Square(h_) + Square(r_)) * W_;
      rim_c_ = Exact(4) * W_ * (Square(h_) * A2_ + Square(r_) * Q_);
      rim_d_ = Square(Exact(8) * W_ * h_ * r_) * A2_ * Q_;
    }
  }

  /// sign(|a| - h - t) = sign(|A| - (h + t) s).
  int SignCap(const Exact& t) const {
    const Exact k = h_ + t;
    if (Sign(k) < 0) return 1;
    return SignOfRootDifference(A2_, Square(k) * W_);
  }

  /// sign(rho - r - t) = sign(sqrt(Q) - (r + t) s).
  int SignSide(const Exact& t) const {
    const Exact k = r_ + t;
    if (Sign(k) < 0) return 1;
    return SignOfRootDifference(Q_, Square(k) * W_);
  }

  /// sign(sqrt((|a| - h)^2 + (rho - r)^2) - t); only in the rim region (|a| > h, rho > r).
  int SignRim(const Exact& t) const {
    if (Sign(t) <= 0) return 1;  // the rim distance is > 0
    // Times W: sign((|A| - h s)^2 + (q - r s)^2 - t^2 W) with q = sqrt(Q)
    //        = sign(M - 2 s (h |A| + r q)),   M = A^2 + Q + (h^2 + r^2 - t^2) W.
    // The subtracted term is > 0 in the rim region, so M <= 0 decides; otherwise square:
    //   sign(M^2 - 4 W (h^2 A^2 + r^2 Q) - 8 W h r |A| q) = sign(N - J q), J > 0, q > 0;
    // again N <= 0 decides, otherwise sign(N^2 - J^2 Q).
    const Exact M = rim_base_ - Square(t) * W_;
    if (Sign(M) <= 0) return -1;
    const Exact N = Square(M) - rim_c_;
    if (Sign(N) <= 0) return -1;
    return Sign(Square(N) - rim_d_);
  }

  /// sign(signed distance - t), where the signed distance is
  /// inside: max(|a| - h, rho - r); side: rho - r; cap: |a| - h; rim: the rim distance.
  int SignDistanceMinus(const Exact& t) const {
    if (outside_axially_ && outside_radially_) return SignRim(t);
    if (outside_axially_) return SignCap(t);
    if (outside_radially_) return SignSide(t);
    return std::max(SignCap(t), SignSide(t));
  }

  /// A double estimate of the distance from the exact terms, only to start the rounding search.
  double Estimate() const {
    const double s = std::sqrt(W_.to_double());
    const double ea = abs_A_.to_double() / s - h_.to_double();
    const double er = std::sqrt(std::max(0.0, Q_.to_double())) / s - r_.to_double();
    return ea > 0.0 && er > 0.0 ? std::hypot(ea, er) : std::max(ea, er);
  }

 private:
  Exact h_, r_;
  Exact W_, abs_A_, A2_, Q_;
  Exact rim_base_, rim_c_, rim_d_;
  bool outside_axially_ = false;
  bool outside_radially_ = false;
};

// Doubles mapped to integers monotonically (adjacent doubles are adjacent integers; -0 == +0).
std::int64_t Key(double x) {
  std::int64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b >= 0 ? b : std::numeric_limits<std::int64_t>::min() - b;
}
double FromKey(std::int64_t k) {
  const std::int64_t b = k >= 0 ? k : std::numeric_limits<std::int64_t>::min() - k;
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
/// The midpoint between the doubles with keys k and k + 1, exactly.
Exact Midpoint(std::int64_t k) {
  return (Exact(FromKey(k)) + Exact(FromKey(k + 1))) * Exact(0.5);
}

/// The double nearest to an exact value v (ties to even), given `sign_minus(t)` = sign(v - t)
/// for exact t. The key k of the answer is the smallest with v <= midpoint(k, k + 1); it is
/// bracketed by galloping out from the estimate's key, then found by bisection.
template <typename SignMinus>
double RoundToNearest(double estimate, const SignMinus& sign_minus) {
  if (sign_minus(Exact(0)) == 0) return 0.0;
  const std::int64_t g = Key(std::isfinite(estimate) ? estimate : 0.0);
  std::int64_t lo, hi;  // v > midpoint(lo, lo + 1) and v <= midpoint(hi, hi + 1)
  int sign_hi;
  const int sign_g = sign_minus(Midpoint(g));
  if (sign_g > 0) {
    lo = g;
    for (std::int64_t step = 1;; step *= 2) {
      hi = g + step;
      sign_hi = sign_minus(Midpoint(hi));
      if (sign_hi <= 0) break;
      lo = hi;
    }
  } else {
    hi = g;
    sign_hi = sign_g;
    for (std::int64_t step = 1;; step *= 2) {
      lo = g - step;
      const int s = sign_minus(Midpoint(lo));
      if (s > 0) break;
      hi = lo;
      sign_hi = s;
    }
  }
  while (hi - lo > 1) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    const int s = sign_minus(Midpoint(mid));
    if (s > 0) {
      lo = mid;
    } else {
      hi = mid;
      sign_hi = s;
    }
  }
  // v exactly halfway between hi and hi + 1: the even one (key parity is mantissa parity).
  if (sign_hi == 0 && (hi & 1) != 0) ++hi;
  return FromKey(hi);
}

void CheckFinite(double x, const char* what) {
  if (!std::isfinite(x)) {
    std::ostringstream msg;
    msg << "exact reference: " << what << " must be finite, got " << x;
    throw std::invalid_argument(msg.str());
  }
}

void CheckFinite(const Vec3& v, const char* what) {
  for (int i = 0; i < 3; ++i) CheckFinite(v[i], what);
}

}  // namespace

ExactPointCylinder ExactPointCylinderDistance(const Vec3& p, const Cylinder& cylinder,
                                              double radius, double delta) {
  CheckFinite(p, "point");
  CheckFinite(cylinder.center, "cylinder centre");
  CheckFinite(cylinder.axis, "cylinder axis");
  CheckFinite(radius, "sphere radius");
  CheckFinite(delta, "delta");
  if (!(cylinder.radius > 0.0 && cylinder.length > 0.0) || !std::isfinite(cylinder.radius) ||
      !std::isfinite(cylinder.length)) {
    std::ostringstream msg;
    msg << "exact reference: cylinder radius and length must be finite and > 0, got "
        << cylinder.radius << " and " << cylinder.length;
    throw std::invalid_argument(msg.str());
  }
  if (cylinder.axis.isZero(0.0)) throw std::invalid_argument("exact reference: zero axis");

  const PointCylinderTerms terms(p, cylinder);
  const auto sign_minus = [&terms](const Exact& t) { return terms.SignDistanceMinus(t); };

  ExactPointCylinder out;
  out.signed_distance = RoundToNearest(terms.Estimate(), sign_minus);
  // max(0, sd) <= T: always when the centre is inside (sd <= 0), if T >= 0.
  const Exact threshold = Exact(radius) + Exact(delta);
  out.within_threshold = Sign(threshold) >= 0 && sign_minus(threshold) <= 0;
  return out;
}

ExactPointCylinder ExactSphereSphere(const Vec3& a, const Vec3& b, double ra, double rb,
                                     double delta) {
  CheckFinite(a, "sphere centre");
  CheckFinite(b, "sphere centre");
  CheckFinite(ra, "sphere radius");
  CheckFinite(rb, "sphere radius");
  CheckFinite(delta, "delta");
  Exact dd(0);
  for (int i = 0; i < 3; ++i) dd = dd + Square(Exact(a[i]) - Exact(b[i]));
  // sign(|a - b| - t): the distance is >= 0, so t < 0 decides; otherwise compare squares.
  const auto sign_minus = [&dd](const Exact& t) {
    return Sign(t) < 0 ? 1 : SignOfRootDifference(dd, Square(t));
  };
  ExactPointCylinder out;
  out.signed_distance = RoundToNearest(std::sqrt(dd.to_double()), sign_minus);
  const Exact threshold = Exact(ra) + Exact(rb) + Exact(delta);
  out.within_threshold = sign_minus(threshold) <= 0;
  return out;
}

}  // namespace vp::geometry
