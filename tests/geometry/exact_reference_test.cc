// The CGAL exact reference: hand cases, exact thresholds, correct rounding against an MPFR
// 256-bit evaluation, agreement with the closed form, exact-touching verdicts, and the
// validate-geometry driver built on it.

#include "geometry/exact_reference.h"

#include "base/rng.h"
#include "geometry/closed_form.h"
#include "geometry/validation.h"

#include <gtest/gtest.h>
#include <mpfr.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vp::geometry {
namespace {

Cylinder MakeCylinder(const Vec3& center, const Vec3& axis, double radius, double length) {
  Cylinder c;
  c.center = center;
  c.axis = axis;
  c.radius = radius;
  c.length = length;
  return c;
}

TEST(ExactReferenceTest, HandComputedCases) {
  const Cylinder c = MakeCylinder({0, 0, 0}, Vec3::UnitZ(), 1.0, 4.0);
  EXPECT_EQ(ExactPointCylinderDistance({3, 0, 1}, c, 0.1, 0.1).signed_distance, 2.0);     // side
  EXPECT_EQ(ExactPointCylinderDistance({0.5, 0, -2.75}, c, 0.1, 0.1).signed_distance, 0.75);  // cap
  EXPECT_EQ(ExactPointCylinderDistance({0, 1.25, 2.25}, c, 0.1, 0.1).signed_distance,
            std::sqrt(0.125));                                                             // rim
  EXPECT_EQ(ExactPointCylinderDistance({0, 0, 0.5}, c, 0.1, 0.1).signed_distance, -1.0);   // inside
  EXPECT_EQ(ExactPointCylinderDistance({0, 0, 1.75}, c, 0.1, 0.1).signed_distance, -0.25);  // axis
  EXPECT_EQ(ExactPointCylinderDistance({1, 0, 0}, c, 0.1, 0.1).signed_distance, 0.0);  // surface
}

TEST(ExactReferenceTest, AxisIsNormalisedExactly) {
  // Axis (0, 3, 4) has norm 5. p = (3, 3, 4): axial 25 / 5 = 5, radial sqrt(34 - 25) = 3,
  // so with radius 1 and half length 2 the rim is sqrt(3^2 + 2^2) = sqrt(13) away.
  const Cylinder c = MakeCylinder({0, 0, 0}, {0, 3, 4}, 1.0, 4.0);
  EXPECT_EQ(ExactPointCylinderDistance({3, 3, 4}, c, 0.0, 0.0).signed_distance, std::sqrt(13.0));
  EXPECT_EQ(ExactPointCylinderDistance({3, 0, 0}, c, 0.0, 0.0).signed_distance, 2.0);
  // Scaling the axis changes nothing.
  const Cylinder up = MakeCylinder({0, 0, 0}, {0, 0, 1}, 1.0, 4.0);
  const Cylinder up2 = MakeCylinder({0, 0, 0}, {0, 0, 2}, 1.0, 4.0);
  EXPECT_EQ(ExactPointCylinderDistance({0.3, 1.7, 2.9}, up, 0, 0).signed_distance,
            ExactPointCylinderDistance({0.3, 1.7, 2.9}, up2, 0, 0).signed_distance);
}

TEST(ExactReferenceTest, ThresholdIsSummedExactly) {
  // Cap distance exactly the double 0.30000000000000004 (= fl(0.1 + 0.2)), but the exact sum
  // 0.1 + 0.2 of the two doubles is 0.3000000000000000166...: not within, although the
  // double comparison sd <= 0.1 + 0.2 says it is.
  const Cylinder c = MakeCylinder({0, 0, -1}, Vec3::UnitZ(), 1.0, 2.0);
  const Vec3 p(0, 0, 0.1 + 0.2);
  const ExactPointCylinder e = ExactPointCylinderDistance(p, c, 0.1, 0.2);
  EXPECT_EQ(e.signed_distance, 0.1 + 0.2);
  EXPECT_FALSE(e.within_threshold);
  EXPECT_TRUE(PointCylinderSignedDistance(p, c) <= 0.1 + 0.2);
  EXPECT_TRUE(ExactPointCylinderDistance(p, c, 0.2, 0.1 + 1e-16).within_threshold);
}

TEST(ExactReferenceTest, InsideIsAlwaysWithinANonNegativeThreshold) {
  const Cylinder c = MakeCylinder({0, 0, 0}, Vec3::UnitZ(), 1.0, 2.0);
  EXPECT_TRUE(ExactPointCylinderDistance({0.2, 0.1, 0.3}, c, 0.0, 0.0).within_threshold);
  EXPECT_FALSE(ExactPointCylinderDistance({0.2, 0.1, 0.3}, c, 0.0, -1e-300).within_threshold);
}

TEST(ExactReferenceTest, SphereSphere) {
  ExactPointCylinder e = ExactSphereSphere({1, 1, 1}, {4, 5, 1}, 2.0, 2.0, 1.0);
  EXPECT_EQ(e.signed_distance, 5.0);
  EXPECT_TRUE(e.within_threshold);
  e = ExactSphereSphere({1, 1, 1}, {4, 5, 1}, 2.0, 2.0, std::nextafter(1.0, 0.0));
  EXPECT_FALSE(e.within_threshold);
  EXPECT_EQ(ExactSphereSphere({0, 0, 0}, {1, 1, 0}, 0, 0, 0).signed_distance, std::sqrt(2.0));
}

TEST(ExactReferenceTest, RejectsInvalidInput) {
  const Cylinder c = MakeCylinder({0, 0, 0}, Vec3::Zero(), 1.0, 2.0);
  EXPECT_THROW(ExactPointCylinderDistance({1, 2, 3}, c, 0.1, 0.1), std::invalid_argument);
  const Cylinder ok = MakeCylinder({0, 0, 0}, Vec3::UnitZ(), 1.0, 2.0);
  EXPECT_THROW(ExactPointCylinderDistance({NAN, 2, 3}, ok, 0.1, 0.1), std::invalid_argument);
  EXPECT_THROW(ExactPointCylinderDistance({1, 2, 3}, MakeCylinder({0, 0, 0}, Vec3::UnitZ(), 0, 1),
                                          0.1, 0.1),
               std::invalid_argument);
}

/// A 256-bit MPFR number, enough for the reference below to be off by far less than the
/// distance between a double and the midpoint to its neighbour.
class Big {
 public:
  Big() {
    mpfr_init2(v_, 256);
    mpfr_set_zero(v_, 1);
  }
  explicit Big(double x) : Big() { mpfr_set_d(v_, x, MPFR_RNDN); }
  Big(const Big& o) : Big() { mpfr_set(v_, o.v_, MPFR_RNDN); }
  Big& operator=(const Big& o) {
    mpfr_set(v_, o.v_, MPFR_RNDN);
    return *this;
  }
  ~Big() { mpfr_clear(v_); }
  friend Big operator+(const Big& a, const Big& b) { return Op(mpfr_add, a, b); }
  friend Big operator-(const Big& a, const Big& b) { return Op(mpfr_sub, a, b); }
  friend Big operator*(const Big& a, const Big& b) { return Op(mpfr_mul, a, b); }
  friend Big operator/(const Big& a, const Big& b) { return Op(mpfr_div, a, b); }
  friend Big Sqrt(const Big& a) {
    Big r;
    mpfr_sqrt(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  friend Big Abs(const Big& a) {
    Big r;
    mpfr_abs(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  int Sign() const { return mpfr_sgn(v_); }
  double ToDouble() const { return mpfr_get_d(v_, MPFR_RNDN); }

 private:
  template <typename F>
  static Big Op(F f, const Big& a, const Big& b) {
    Big r;
    f(r.v_, a.v_, b.v_, MPFR_RNDN);
    return r;
  }
  mpfr_t v_;
};

/// The signed distance evaluated in 256-bit floating point, rounded to double at the end.
double MpfrSignedDistance(const Vec3& p, const Cylinder& c) {
  Big A, D, W;
  for (int i = 0; i < 3; ++i) {
    const Big d = Big(p[i]) - Big(c.center[i]);
    A = A + d * Big(c.axis[i]);
    D = D + d * d;
    W = W + Big(c.axis[i]) * Big(c.axis[i]);
  }
  const Big a = Abs(A) / Sqrt(W);
  const Big rho = Sqrt(D - A * A / W);
  const Big ea = a - Big(0.5 * c.length), er = rho - Big(c.radius);
  if (ea.Sign() > 0 && er.Sign() > 0) return Sqrt(ea * ea + er * er).ToDouble();
  if (ea.Sign() > 0) return ea.ToDouble();
  if (er.Sign() > 0) return er.ToDouble();
  return ((ea - er).Sign() > 0 ? ea : er).ToDouble();
}

Vec3 RandomUnit(core::Rng* rng) {
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = rng->Normal();
  return v.normalized();
}

TEST(ExactReferenceTest, RoundsCorrectlyAgainstMpfr) {
  core::Rng rng(5);
  for (int i = 0; i < 5000; ++i) {
    Cylinder c;
    for (int k = 0; k < 3; ++k) c.center[k] = rng.Uniform(-2, 2);
    c.axis = i % 2 ? RandomUnit(&rng) : Vec3::UnitY();
    c.radius = rng.Uniform(0.05, 0.5);
    c.length = rng.Uniform(0.1, 2.0);
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = c.center[k] + rng.Uniform(-1.5, 1.5);
    ASSERT_EQ(ExactPointCylinderDistance(p, c, 0.1, 0.1).signed_distance,
              MpfrSignedDistance(p, c))
        << "p " << p.transpose() << " c " << c.center.transpose() << " u "
        << c.axis.transpose() << " r " << c.radius << " l " << c.length;
  }
}

TEST(ExactReferenceTest, ClosedFormAgreesOnRandomSamples) {
  // Points near the surface as well as far: offsets from the surface of 10^U(-12, 0.5) m.
  core::Rng rng(9);
  int near_threshold = 0;
  for (int i = 0; i < 20000; ++i) {
    Cylinder c;
    for (int k = 0; k < 3; ++k) c.center[k] = rng.Uniform(-2, 2);
    c.axis = RandomUnit(&rng);
    c.radius = rng.Uniform(0.05, 0.5);
    c.length = rng.Uniform(0.1, 2.0);
    const double radius = 0.1, delta = 0.1;
    const Vec3 e = AnyPerpendicular(c.axis);
    const double offset = std::pow(10.0, rng.Uniform(-12, 0.5)) * (rng.Below(2) ? 1 : -1);
    const double axial = rng.Uniform(-1.2, 1.2) * c.half_length();
    const Vec3 p = c.center + axial * c.axis + (c.radius + radius + delta + offset) * e;
    const double cf = PointCylinderSignedDistance(p, c);
    const ExactPointCylinder ex = ExactPointCylinderDistance(p, c, radius, delta);
    ASSERT_NEAR(cf, ex.signed_distance, 1e-9) << "p " << p.transpose();
    // Verdicts must agree wherever rounding cannot reach the threshold.
    if (std::abs(cf - (radius + delta)) > 1e-14) {
      ASSERT_EQ(std::max(0.0, cf) <= radius + delta, ex.within_threshold) << "p " << p.transpose();
    } else {
      ++near_threshold;
    }
  }
  EXPECT_LT(near_threshold, 10);
}

TEST(ExactReferenceTest, ExactTouchingVerdictsMatchTheClosedForm) {
  // Dyadic inputs for which contact is exactly representable: sphere radius 0.1875 plus
  // delta 0.125 is exactly 0.3125 = 5/16, rims reached along 3/16 and 4/16 legs.
  const double R = 0.1875, delta = 0.125, T = 0.3125;
  const Vec3 axes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  int checked = 0;
  for (const Vec3& u : axes) {
    const Cylinder c = MakeCylinder({0.5, -0.25, 1.0}, u, 0.25, 1.0);
    const Vec3 e = AnyPerpendicular(u);  // a world axis, exactly, for world-axis u
    const Vec3 touching[] = {
        c.center + 0.25 * u + (0.25 + T) * e,                // side
        c.center + (0.5 + T) * u + 0.125 * e,                // cap
        c.center - (0.5 + T) * u,                            // cap, on the axis
        c.center + (0.5 + 0.1875) * u + (0.25 + 0.25) * e,   // rim, legs 3/16 and 4/16
        c.center - (0.5 + 0.25) * u - (0.25 + 0.1875) * e,   // rim, legs 4/16 and 3/16
    };
    for (const Vec3& p : touching) {
      SCOPED_TRACE(testing::Message() << "u " << u.transpose() << " p " << p.transpose());
      const ExactPointCylinder ex = ExactPointCylinderDistance(p, c, R, delta);
      const double cf = PointCylinderSignedDistance(p, c);
      EXPECT_EQ(ex.signed_distance, T);
      EXPECT_TRUE(ex.within_threshold);
      EXPECT_EQ(cf, T);
      EXPECT_EQ(std::max(0.0, cf) <= R + delta, ex.within_threshold);
      // 2^-40 m (~1e-12) farther out along every non-zero offset component, still exactly
      // representable: both say "not within".
      const Vec3 out = p + std::ldexp(1.0, -40) * (p - c.center).cwiseSign();
      const ExactPointCylinder ex_out = ExactPointCylinderDistance(out, c, R, delta);
      EXPECT_FALSE(ex_out.within_threshold);
      EXPECT_EQ(std::max(0.0, PointCylinderSignedDistance(out, c)) <= R + delta,
                ex_out.within_threshold);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 20);
}

TEST(ValidateGeometryTest, SmallRunPassesAndCoversEveryCase) {
  ValidationOptions options;
  options.samples = 16000;
  options.seed = 3;
  const ValidationReport r = ValidateGeometry(options);
  EXPECT_TRUE(r.passed);
  EXPECT_EQ(r.samples, 16000);
  std::int64_t total = 0;
  for (std::int64_t n : r.samples_by_case) {
    EXPECT_EQ(n, 2000);
    total += n;
  }
  EXPECT_EQ(total, r.samples);
  EXPECT_EQ(r.closed_form.verdict_disagreements, 0);
  EXPECT_EQ(r.closed_form.failures, 0);
  EXPECT_LE(r.closed_form.max_abs_error, 1e-9);
  EXPECT_GT(r.closed_form.max_abs_error, 0.0) << "some samples should round differently";
  EXPECT_EQ(r.fcl.failures, 0);
  EXPECT_LE(r.fcl.max_abs_error, 1e-9);
  EXPECT_GT(r.closed_form.ns_per_query, 0.0);
  EXPECT_GT(r.fcl.ns_per_query, 0.0);
  EXPECT_GT(r.exact_ns_per_query, 0.0);

  std::ostringstream out;
  PrintValidationReport(r, options, out);
  for (const char* s : {"16000 samples", "seed 3", "closed form", "fcl", "cgal exact",
                        "exact touching", "sphere-sphere", "oblique axis", "PASSED"}) {
    EXPECT_NE(out.str().find(s), std::string::npos) << s << " missing in:\n" << out.str();
  }
}

TEST(ValidateGeometryTest, SameSeedSameReport) {
  ValidationOptions options;
  options.samples = 8000;
  options.seed = 21;
  const ValidationReport a = ValidateGeometry(options);
  const ValidationReport b = ValidateGeometry(options);
  EXPECT_EQ(a.closed_form.max_abs_error, b.closed_form.max_abs_error);
  EXPECT_EQ(a.fcl.max_abs_error, b.fcl.max_abs_error);
  EXPECT_EQ(a.fcl.verdict_disagreements, b.fcl.verdict_disagreements);
  EXPECT_EQ(a.passed, b.passed);
}

TEST(ValidateGeometryTest, RejectsInvalidOptions) {
  ValidationOptions options;
  options.samples = 0;
  EXPECT_THROW(ValidateGeometry(options), std::invalid_argument);
  options.samples = 10;
  options.delta = -0.1;
  EXPECT_THROW(ValidateGeometry(options), std::invalid_argument);
}

}  // namespace
}  // namespace vp::geometry
