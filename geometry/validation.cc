#include "geometry/validation.h"

#include "base/format.h"
#include "base/rng.h"
#include "geometry/closed_form.h"
#include "geometry/exact_reference.h"
#include "geometry/fcl_backend.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace vp::geometry {
namespace {

/// Generator cases, in equal shares (sample i has case i mod kNumCases); they index
/// ValidationReport::samples_by_case.
enum Case : int {
  kFar,           ///< well outside: 0.01 m to 3 m beyond the threshold
  kNearSide,      ///< centre within 1e-12..1e-3 m of the threshold, either sign, side region
  kNearCap,       ///< same, cap region
  kNearRim,       ///< same, rim (corner) region
  kInside,        ///< centre inside the solid cylinder (uniform, just below the surface, on axis)
  kTouching,      ///< exactly at the threshold, exactly representable (see MakeTouching)
  kOblique,       ///< random unit axis, any of far / near side / cap / rim / inside
  kSphereSphere,  ///< two spheres: far, near the threshold, overlapping, exactly touching
  kNumCases
};
constexpr const char* kCaseNames[kNumCases] = {
    "far outside", "near side", "near cap", "near rim",
    "inside", "exact touching", "oblique axis", "sphere-sphere"};
static_assert(kNumCases == sizeof(ValidationReport::samples_by_case) / sizeof(std::int64_t),
              "one report slot per generator case");

/// One configuration. Sphere-cylinder: a sphere (center, radius) against `cylinder`.
/// Sphere-sphere: spheres (center, radius) and (other, other_radius).
struct Sample {
  Case kind = kFar;
  Vec3 center = Vec3::Zero();
  double radius = 0.0;  ///< sphere radius, m
  double delta = 0.0;   ///< collision margin of this sample, m
  Cylinder cylinder;
  Vec3 other = Vec3::Zero();
  double other_radius = 0.0;
};

/// What one backend said about one sample.
struct Outcome {
  bool ok = true;
  double distance = 0.0;  ///< centre signed distance (sphere-sphere: centre distance), m
  bool within = false;    ///< collision verdict: max(0, distance) <= radius(es) + delta
};

enum class Feature { kSide, kCap, kRim };

class SampleGenerator {
 public:
  SampleGenerator(std::uint64_t seed, double delta) : rng_(seed), delta_(delta) {}

  Sample Make(std::int64_t index) {
    const Case kind = static_cast<Case>(index % kNumCases);
    switch (kind) {
      case kTouching: return MakeTouching();
      case kSphereSphere: return MakeSphereSphere();
      case kOblique: {
        static constexpr Case kSubcases[] = {kFar, kNearSide, kNearCap, kNearRim, kInside};
        const Case subcase = kSubcases[rng_.Below(5)];
        Sample s = MakeCylinderCase(subcase, RandomUnit());
        s.kind = kOblique;
        return s;
      }
      default: return MakeCylinderCase(kind, RandomWorldAxis());
    }
  }

 private:
  Vec3 RandomUnit() {
    for (;;) {
      Vec3 v;
      for (int i = 0; i < 3; ++i) v[i] = rng_.Normal();
      const double n = v.norm();
      if (n > 1e-3) return v / n;
    }
  }
  Vec3 RandomWorldAxis() {
    Vec3 u = Vec3::Zero();
    const int i = static_cast<int>(rng_.Below(3));
    u[i] = Sign();
    return u;
  }
  double Sign() { return rng_.Below(2) ? 1.0 : -1.0; }
  /// A random multiple of `step` in [lo, hi] steps (exact for power-of-two steps).
  double Grid(int lo, int hi, double step) {
    return step * (lo + static_cast<int>(rng_.Below(static_cast<std::uint32_t>(hi - lo + 1))));
  }
  // Components drawn one by one: argument evaluation order is unspecified in C++.
  Vec3 GridPoint(int lo, int hi, double step) {
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = Grid(lo, hi, step);
    return v;
  }
  Vec3 UniformPoint(double lo, double hi) {
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = rng_.Uniform(lo, hi);
    return v;
  }
  /// 10^U(lo, hi): offsets spread evenly over orders of magnitude.
  double LogUniform(double lo_exp, double hi_exp) {
    return std::pow(10.0, rng_.Uniform(lo_exp, hi_exp));
  }
  /// LogUniform with a random sign.
  double SignedLogUniform(double lo_exp, double hi_exp) {
    const double sign = Sign();
    return sign * LogUniform(lo_exp, hi_exp);
  }
  /// A unit vector perpendicular to the unit axis u, uniform in angle.
  Vec3 RandomPerpendicular(const Vec3& u) {
    const Vec3 e1 = AnyPerpendicular(u);
    const Vec3 e2 = u.cross(e1);
    const double phi = rng_.Uniform(0.0, 6.283185307179586);
    return std::cos(phi) * e1 + std::sin(phi) * e2;
  }

  /// A point at surface distance `dist` > 0 from cylinder c, its nearest point on `feature`.
  Vec3 PointOutside(const Cylinder& c, Feature feature, double dist) {
    const double h = c.half_length();
    const Vec3 e = RandomPerpendicular(c.axis);
    double axial = 0.0, radial = 0.0;
    switch (feature) {
      case Feature::kSide:
        axial = rng_.Uniform(-0.95, 0.95) * h;
        radial = c.radius + dist;
        break;
      case Feature::kCap:
        axial = Sign() * (h + dist);
        radial = rng_.Uniform(0.0, 0.95) * c.radius;
        break;
      case Feature::kRim: {
        const double theta = rng_.Uniform(0.05, 1.5208);  // keep off the side and cap regions
        axial = Sign() * (h + dist * std::cos(theta));
        radial = c.radius + dist * std::sin(theta);
        break;
      }
    }
    return c.center + axial * c.axis + radial * e;
  }

  /// A point inside the solid: uniform, just below the side or a cap, or on the axis.
  Vec3 PointInside(const Cylinder& c) {
    const double h = c.half_length();
    const Vec3 e = RandomPerpendicular(c.axis);
    double axial = rng_.Uniform(-1.0, 1.0) * h;
    double radial = std::sqrt(rng_.Uniform()) * c.radius;
    switch (rng_.Below(4)) {
      case 0: radial = c.radius - LogUniform(-12, -3) * c.radius; break;
      case 1: {
        const double sign = Sign();
        axial = sign * (h - LogUniform(-12, -3) * h);
        break;
      }
      case 2: radial = 0.0; break;
      default: break;
    }
    return c.center + axial * c.axis + radial * e;
  }

  Sample MakeCylinderCase(Case kind, const Vec3& axis) {
    Sample s;
    s.kind = kind;
    s.delta = delta_;
    s.radius = rng_.Uniform(0.02, 0.3);
    s.cylinder.center = UniformPoint(-2, 2);
    s.cylinder.axis = axis;
    s.cylinder.radius = rng_.Uniform(0.05, 0.5);
    s.cylinder.length = rng_.Uniform(0.1, 2.0);
    const double threshold = s.radius + s.delta;
    static constexpr Feature kFeatures[] = {Feature::kSide, Feature::kCap, Feature::kRim};
    switch (kind) {
      case kFar: {
        const Feature f = kFeatures[rng_.Below(3)];
        s.center = PointOutside(s.cylinder, f, threshold + LogUniform(-2, 0.5));
        break;
      }
      case kNearSide:
      case kNearCap:
      case kNearRim: {
        const Feature f = kind == kNearSide ? Feature::kSide
                          : kind == kNearCap ? Feature::kCap
                                             : Feature::kRim;
        s.center = PointOutside(s.cylinder, f, threshold + SignedLogUniform(-12, -3));
        break;
      }
      default:
        s.center = PointInside(s.cylinder);
        break;
    }
    return s;
  }

  // Exact touching. A double configuration at an oblique axis is never exactly at contact:
  // rounding the inputs moves it off by ~1e-16, and that rounding, not the formula, would
  // decide the verdict. So contact is generated where it is exactly representable:
  // world-axis cylinders, every value a small multiple of a power of two, the threshold
  // T = 5 units (sphere radius 3 units + delta 2 units, e.g. 0.1875 + 0.125 = 0.3125), and
  // rims reached along 3-4-5 legs (3 units axially, 4 radially, or swapped). The closed form
  // then computes every intermediate exactly, so its verdict must be "touching" too. Oblique
  // near-contact is covered by the near-* cases at offsets >= 1e-12 m.
  Sample MakeTouching() {
    const double unit = std::ldexp(1.0, -3 - static_cast<int>(rng_.Below(3)));  // 1/8..1/32
    Sample s;
    s.kind = kTouching;
    s.radius = 3 * unit;
    s.delta = 2 * unit;
    const double t = 5 * unit;
    Cylinder& c = s.cylinder;
    c.center = GridPoint(-32, 32, 1.0 / 16);
    c.axis = RandomWorldAxis();
    c.radius = Grid(1, 16, 1.0 / 16);
    c.length = Grid(1, 16, 1.0 / 8);
    // A world axis perpendicular to the cylinder's, random sign.
    int k = static_cast<int>(rng_.Below(3));
    while (c.axis[k] != 0.0) k = (k + 1) % 3;
    Vec3 e = Vec3::Zero();
    e[k] = Sign();
    const double h = c.half_length();
    switch (rng_.Below(3)) {
      case 0:  // side
        s.center = c.center + Grid(-8, 8, h / 8) * c.axis + (c.radius + t) * e;
        break;
      case 1: {  // cap, radial offset well inside the radius
        const double axial = Sign() * (h + t);
        s.center = c.center + axial * c.axis + Grid(-8, 8, c.radius / 16) * e;
        break;
      }
      default: {  // rim
        const bool legs_swapped = rng_.Below(2) != 0;
        const double along = (legs_swapped ? 4 : 3) * unit;
        const double across = (legs_swapped ? 3 : 4) * unit;
        const double axial = Sign() * (h + along);
        s.center = c.center + axial * c.axis + (c.radius + across) * e;
      }
    }
    return s;
  }

  Sample MakeSphereSphere() {
    Sample s;
    s.kind = kSphereSphere;
    if (rng_.Below(4) == 0) {
      // Exactly touching, as in MakeTouching: radii 2 + 2 units, delta 1 unit, centres 5
      // units apart along a 3-4-5 direction in a world plane.
      const double unit = std::ldexp(1.0, -3 - static_cast<int>(rng_.Below(3)));
      s.radius = s.other_radius = 2 * unit;
      s.delta = unit;
      s.center = GridPoint(-32, 32, 1.0 / 16);
      Vec3 d = Vec3::Zero();
      const int i = static_cast<int>(rng_.Below(3));
      const int j = (i + 1 + static_cast<int>(rng_.Below(2))) % 3;
      d[i] = Sign() * 3 * unit;
      d[j] = Sign() * 4 * unit;
      s.other = s.center + d;
      return s;
    }
    s.delta = delta_;
    s.radius = rng_.Uniform(0.02, 0.3);
    s.other_radius = rng_.Uniform(0.02, 0.3);
    s.center = UniformPoint(-2, 2);
    const double threshold = s.radius + s.other_radius + s.delta;
    double dist = 0.0;
    switch (rng_.Below(3)) {
      case 0: dist = threshold + LogUniform(-2, 0.5); break;
      case 1: dist = threshold + SignedLogUniform(-12, -3); break;
      default: dist = rng_.Uniform() * threshold; break;
    }
    s.other = s.center + dist * RandomUnit();
    return s;
  }

  core::Rng rng_;
  double delta_;
};

Outcome ClosedForm(const Sample& s) {
  Outcome o;
  if (s.kind == kSphereSphere) {
    const DistanceResult r =
        SphereSphereDistance({s.center, s.radius}, {s.other, s.other_radius}, {false});
    o.distance = r.distance + s.radius + s.other_radius;
    o.within = r.distance <= s.delta;
  } else {
    o.distance = PointCylinderSignedDistance(s.center, s.cylinder);
    o.within = std::max(0.0, o.distance) <= s.radius + s.delta;
  }
  o.ok = std::isfinite(o.distance);
  return o;
}

Outcome Fcl(const Sample& s) {
  const FclDistanceResult r = FclSphereCylinderDistance({s.center, s.radius}, s.cylinder, {false});
  Outcome o;
  o.ok = r.ok;
  o.distance = r.result.distance + s.radius;  // surface distance back to the centre's
  o.within = std::max(0.0, o.distance) <= s.radius + s.delta;
  return o;
}

Outcome Exact(const Sample& s) {
  const ExactPointCylinder e =
      s.kind == kSphereSphere
          ? ExactSphereSphere(s.center, s.other, s.radius, s.other_radius, s.delta)
          : ExactPointCylinderDistance(s.center, s.cylinder, s.radius, s.delta);
  Outcome o;
  o.distance = e.signed_distance;
  o.within = e.within_threshold;
  return o;
}

/// Runs `backend` over the samples that `use` selects; returns the elapsed time, s.
template <typename Backend, typename Use>
double TimedPass(const std::vector<Sample>& samples, const Backend& backend, const Use& use,
                 std::vector<Outcome>* out) {
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (use(samples[i])) (*out)[i] = backend(samples[i]);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Accumulate(const Outcome& got, const Outcome& exact, BackendReport* r) {
  if (!got.ok) {
    ++r->failures;
    return;
  }
  r->max_abs_error = std::max(r->max_abs_error, std::abs(got.distance - exact.distance));
  if (got.within != exact.within) ++r->verdict_disagreements;
}

}  // namespace

ValidationReport ValidateGeometry(const ValidationOptions& options) {
  if (options.samples <= 0 || !(options.delta >= 0.0) || !std::isfinite(options.delta) ||
      !(options.tolerance > 0.0)) {
    throw std::invalid_argument("ValidateGeometry: need samples > 0, finite delta >= 0 and "
                                "tolerance > 0");
  }
  ValidationReport report;
  report.samples = options.samples;
  SampleGenerator generator(options.seed, options.delta);

  // Chunks keep memory small; within a chunk each backend runs in its own pass so that one's
  // caches and branch history do not pollute another's timing.
  constexpr std::int64_t kChunk = 4096;
  std::vector<Sample> samples;
  std::vector<Outcome> closed(kChunk), fcl(kChunk), exact(kChunk);
  double t_closed = 0.0, t_fcl = 0.0, t_exact = 0.0;
  std::int64_t fcl_queries = 0;
  const auto all = [](const Sample&) { return true; };
  const auto with_cylinder = [](const Sample& s) { return s.kind != kSphereSphere; };

  for (std::int64_t first = 0; first < options.samples; first += kChunk) {
    const std::int64_t n = std::min(kChunk, options.samples - first);
    samples.clear();
    for (std::int64_t i = 0; i < n; ++i) samples.push_back(generator.Make(first + i));
    closed.resize(n);
    fcl.resize(n);
    exact.resize(n);
    t_closed += TimedPass(samples, ClosedForm, all, &closed);
    t_fcl += TimedPass(samples, Fcl, with_cylinder, &fcl);
    t_exact += TimedPass(samples, Exact, all, &exact);

    for (std::int64_t i = 0; i < n; ++i) {
      const Sample& s = samples[i];
      ++report.samples_by_case[s.kind];
      Accumulate(closed[i], exact[i], &report.closed_form);
      if (with_cylinder(s)) {
        ++fcl_queries;
        Accumulate(fcl[i], exact[i], &report.fcl);
      }
    }
  }

  const double n = static_cast<double>(options.samples);
  report.closed_form.ns_per_query = 1e9 * t_closed / n;
  report.fcl.ns_per_query = fcl_queries > 0 ? 1e9 * t_fcl / fcl_queries : 0.0;
  report.exact_ns_per_query = 1e9 * t_exact / n;
  const BackendReport& cf = report.closed_form;
  report.passed = cf.verdict_disagreements == 0 && cf.failures == 0 &&
                  cf.max_abs_error <= options.tolerance;
  return report;
}

void PrintValidationReport(const ValidationReport& report, const ValidationOptions& options,
                           std::ostream& out) {
  out << io::Format("validate-geometry: %lld samples, seed %llu, delta %g m, tolerance %g m\n",
                static_cast<long long>(report.samples),
                static_cast<unsigned long long>(options.seed), options.delta, options.tolerance);
  out << "\nsamples per case\n";
  for (int c = 0; c < kNumCases; ++c) {
    out << io::Format("  %-16s %10lld\n", kCaseNames[c],
                  static_cast<long long>(report.samples_by_case[c]));
  }
  out << io::Format("\n%-12s %16s %22s %10s %12s\n", "backend",
                "max |error| (m)", "verdict disagreements", "failures", "ns/query");
  const auto row = [&](const char* name, const BackendReport& r) {
    out << io::Format("%-12s %16.3e %22lld %10lld %12.1f\n", name,
                  r.max_abs_error, static_cast<long long>(r.verdict_disagreements),
                  static_cast<long long>(r.failures), r.ns_per_query);
  };
  row("closed form", report.closed_form);
  row("fcl", report.fcl);
  out << io::Format("%-12s %16s %22s %10s %12.1f\n", "cgal exact", "reference",
                "-", "-", report.exact_ns_per_query);
  out << io::Format("\nErrors: centre signed distance (sphere-sphere: centre distance) against CGAL "
                "exact, rounded once.\nFCL runs on the %lld sphere-cylinder samples only. "
                "Exact-touching samples use their own\ndyadic radius and delta (3 + 2 units of "
                "1/8, 1/16 or 1/32 m) so that contact is representable.\n",
                static_cast<long long>(report.samples - report.samples_by_case[kSphereSphere]));
  out << io::Format("%s: closed form %s (needs 0 verdict disagreements, 0 failures, max error <= "
                "%g m)\n",
                report.passed ? "PASSED" : "FAILED", report.passed ? "agrees" : "disagrees",
                options.tolerance);
}

}  // namespace vp::geometry
