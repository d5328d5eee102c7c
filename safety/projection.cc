#include "safety/projection.h"

#include "core/simulator.h"
#include "core/world_view.h"
#include "geometry/closed_form.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vp::safety {
namespace {

// Same tolerance as the simulator's limit penalty: a command at the limit up to rounding is
// within the limit.
constexpr double kLimitTolerance = 1e-9;

// Active-set Newton: iteration cap and residual tolerance (scaled units, m/s^2).
constexpr int kNewtonIterations = 20;
constexpr double kNewtonTolerance = 1e-10;

bool Finite(const Vec3& a) { return a.allFinite(); }

}  // namespace

ConstraintValue EvaluateConstraint(const ProjectionProblem& problem, int row, const Vec3& a,
                                   bool hessian) {
  ConstraintValue out;
  if (row == 0) {
    // (A^2 - |a|^2) / (2A): the acceleration ball, ~ A - |a| near its boundary.
    const double A = problem.a_limit;
    out.value = (A * A - a.squaredNorm()) / (2.0 * A);
    out.gradient = -a / A;
    if (hessian) out.hessian = -Mat3::Identity() / A;
    return out;
  }
  if (row == 1) {
    // (V^2 - |w|^2) / (2 V dt) with w = v + dt a: ~ (V - |w|) / dt, in m/s^2.
    const double V = problem.v_limit;
    const Vec3 w = problem.v + problem.dt * a;
    out.value = (V * V - w.squaredNorm()) / (2.0 * V * problem.dt);
    out.gradient = -w / V;
    if (hessian) out.hessian = -(problem.dt / V) * Mat3::Identity();
    return out;
  }
  // (D(y) - T - B(ã)) / scale with y = y(ã); chain rule dy/dã = c I.
  const CollisionConstraint& k = problem.constraints[row - 2];
  const double c = problem.position_gain();
  const Vec3 y = problem.NextPosition(a);
  double distance;
  Vec3 d_gradient;  // dD/dy
  Mat3 d_hessian = Mat3::Zero();  // d2D/dy2
  if (k.is_sphere()) {
    const Vec3 d = y - k.center;
    distance = d.norm();
    const Vec3 unit = distance > 0.0 ? Vec3(d / distance) : Vec3::Zero();
    d_gradient = unit;
    if (hessian && distance > 0.0) {
      d_hessian = (Mat3::Identity() - unit * unit.transpose()) / distance;
    }
  } else {
    const geometry::DistanceDerivatives cd = geometry::SignedDistanceDerivatives(y, *k.shape);
    distance = cd.distance;
    d_gradient = cd.gradient;
    d_hessian = cd.hessian;
  }
  double value = distance - k.threshold;
  Vec3 gradient = c * d_gradient;
  Mat3 h = c * c * d_hessian;
  const double b = problem.braking_decel;
  if (b > 0.0) {
    // B = s^2 / (2b) for closing speed s > 0, with s linear in ã: C^1, piecewise quadratic.
    const double s = -k.normal.dot(problem.v + problem.dt * a - k.velocity);
    if (s > 0.0) {
      value -= s * s / (2.0 * b);
      gradient += (s / b) * problem.dt * k.normal;
      h -= (problem.dt * problem.dt / b) * k.normal * k.normal.transpose();
    }
  }
  out.value = value / k.scale;
  out.gradient = gradient / k.scale;
  if (hessian) out.hessian = h / k.scale;
  return out;
}

double MinConstraint(const ProjectionProblem& problem, const Vec3& a) {
  double lowest = 1e300;
  for (int row = 0; row < problem.num_constraints(); ++row) {
    const double g = EvaluateConstraint(problem, row, a, false).value;
    // NaN (a broken neighbour state) must read as violated.
    if (!(g >= lowest)) lowest = std::isnan(g) ? -1e300 : g;
  }
  return lowest;
}

namespace {

// Newton on the KKT conditions of `active` held at equality:
//   2 (x - a) - sum mu_j grad g_j(x) = 0,  g_j(x) = 0.
// The first step from (a, 0) is the projection onto the linearised constraints; they are
// nearly linear, so few follow. False if it does not converge.
bool SolveKkt(const ProjectionProblem& problem, const int* active, int count, Vec3* x_out,
              double* mu) {
  // At most 3 variables + 3 multipliers: fixed-capacity matrices, no allocation.
  using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  const int n = 3 + count;
  const Vec3& a = problem.nominal;
  const double tolerance = kNewtonTolerance * std::max(1.0, a.norm());
  Vec3 x = a;
  for (int j = 0; j < count; ++j) mu[j] = 0.0;
  for (int it = 0; it < kNewtonIterations; ++it) {
    MatN jac = MatN::Zero(n, n);
    VecN res(n);
    Vec3 stationarity = 2.0 * (x - a);
    Mat3 hess = 2.0 * Mat3::Identity();
    for (int j = 0; j < count; ++j) {
      const ConstraintValue g = EvaluateConstraint(problem, active[j], x, true);
      stationarity -= mu[j] * g.gradient;
      hess -= mu[j] * g.hessian;
      jac.block(0, 3 + j, 3, 1) = -g.gradient;
      jac.block(3 + j, 0, 1, 3) = g.gradient.transpose();
      res[3 + j] = g.value;
    }
    res.head(3) = stationarity;
    jac.topLeftCorner(3, 3) = hess;
    if (!res.allFinite()) return false;
    if (res.cwiseAbs().maxCoeff() < tolerance) {
      *x_out = x;
      return true;
    }
    const VecN step = jac.fullPivLu().solve(-res);
    if (!step.allFinite()) return false;
    x += step.head(3);
    for (int j = 0; j < count; ++j) mu[j] += step[3 + j];
  }
  return false;
}

// The certificate of projection.h for a KKT point (x, mu) of `active`.
bool Certify(const ProjectionProblem& problem, const int* active, int count, const Vec3& x,
             const double* mu) {
  double curvature = 2.0;
  for (int j = 0; j < count; ++j) {
    if (mu[j] < 0.0) return false;
    if (active[j] == 0) {
      curvature += mu[j] / problem.a_limit;
    } else if (active[j] == 1) {
      curvature += mu[j] * problem.dt / problem.v_limit;
    } else {
      curvature -= mu[j] * problem.constraints[active[j] - 2].curvature_bound;
    }
  }
  return curvature >= 0.0 && MinConstraint(problem, x) >= -kFeasibilityTolerance;
}

}  // namespace

bool SolveActiveSet(const ProjectionProblem& problem, const int* active, int count, Vec3* a) {
  double mu[3];
  Vec3 x;
  if (count < 1 || count > 3 || !SolveKkt(problem, active, count, &x, mu)) return false;
  *a = x;
  return Certify(problem, active, count, x, mu);
}

bool CertifiedProjection(const ProjectionProblem& problem, int max_collision_rows, Vec3* a,
                         Vec3* start) {
  constexpr int kMaxStarts = 3;      // violated constraints to start a search from
  constexpr int kMaxIterations = 6;  // set changes per search
  const int m = problem.num_constraints();
  double start_score = MinConstraint(problem, *start);
  auto value = [&](int row, const Vec3& x) {
    const double g = EvaluateConstraint(problem, row, x, false).value;
    return std::isnan(g) ? -1e300 : g;
  };

  // Violated rows at the nominal command, most violated first (the first kMaxViolated).
  constexpr int kMaxViolated = 66;  // 2 limits + SafetyConfig's most collision constraints
  int violated[kMaxViolated];
  int num_violated = 0;
  for (int row = 0; row < m && num_violated < kMaxViolated; ++row) {
    if (value(row, problem.nominal) < 0.0) violated[num_violated++] = row;
  }
  std::sort(violated, violated + num_violated, [&](int r0, int r1) {
    return value(r0, problem.nominal) < value(r1, problem.nominal);
  });

  for (int s = 0; s < std::min(num_violated, kMaxStarts); ++s) {
    int active[3] = {violated[s]};
    int count = 1;
    for (int it = 0; it < kMaxIterations; ++it) {
      double mu[3];
      Vec3 x;
      if (!SolveKkt(problem, active, count, &x, mu)) break;
      if (Certify(problem, active, count, x, mu)) {
        *a = x;
        return true;
      }
      const double score = MinConstraint(problem, x);
      if (score > start_score) {
        *start = x;
        start_score = score;
      }
      // Drop the most negative multiplier, else add the most violated constraint.
      const int neg = static_cast<int>(std::min_element(mu, mu + count) - mu);
      if (mu[neg] < 0.0) {
        if (count == 1) break;
        std::copy(active + neg + 1, active + count, active + neg);
        --count;
        continue;
      }
      int worst = -1;
      for (int row = 0; row < m; ++row) {
        if (std::find(active, active + count, row) != active + count) continue;
        if (value(row, x) < -kFeasibilityTolerance &&
            (worst < 0 || value(row, x) < value(worst, x))) {
          worst = row;
        }
      }
      const int collisions =
          static_cast<int>(std::count_if(active, active + count, [](int r) { return r >= 2; }));
      if (worst < 0 || count == 3 || (worst >= 2 && collisions >= max_collision_rows)) break;
      active[count++] = worst;
    }
  }
  return false;
}

bool ProvablyInfeasiblePair(const ProjectionProblem& problem) {
  const int n = static_cast<int>(problem.constraints.size());
  const double A = problem.a_limit;
  for (int i = 0; i < n; ++i) {
    const ConstraintValue gi = EvaluateConstraint(problem, 2 + i, Vec3::Zero(), false);
    const double mi = problem.constraints[i].curvature_bound;
    for (int j = i + 1; j < n; ++j) {
      const ConstraintValue gj = EvaluateConstraint(problem, 2 + j, Vec3::Zero(), false);
      const double mj = problem.constraints[j].curvature_bound;
      // Upper bound of the combination over the ball; convex in t.
      auto bound = [&](double t) {
        return (1 - t) * gi.value + t * gj.value +
               A * ((1 - t) * gi.gradient + t * gj.gradient).norm() +
               0.5 * A * A * ((1 - t) * mi + t * mj);
      };
      double lo = 0.0, hi = 1.0;
      for (int it = 0; it < 40; ++it) {  // ternary search to 1e-7
        const double m0 = lo + (hi - lo) / 3, m1 = hi - (hi - lo) / 3;
        if (bound(m0) < bound(m1)) {
          hi = m1;
        } else {
          lo = m0;
        }
      }
      if (bound(0.5 * (lo + hi)) < 0.0) return true;  // NaN or inf never certifies
    }
  }
  return false;
}

NominalCheck BuildProblem(const core::Model& model, const core::EpisodeState& state, int uav,
                          const Vec3& nominal, const ProblemOptions& options,
                          ProjectionProblem* problem) {
  const core::ScenarioConfig& cfg = model.config();
  const core::UavState& self = state.uavs[uav];
  problem->nominal = nominal;
  problem->p = self.p;
  problem->v = self.v;
  problem->dt = cfg.dt;
  problem->a_limit = cfg.a_max * (1.0 - options.limit_shrink);
  problem->v_limit = cfg.v_max * (1.0 - options.limit_shrink);
  problem->braking_decel = options.braking_decel;
  problem->constraints.clear();

  NominalCheck check;
  check.safe = nominal.norm() <= cfg.a_max * (1.0 + kLimitTolerance) &&
               (self.v + cfg.dt * nominal).norm() <= cfg.v_max * (1.0 + kLimitTolerance);
  check.provably_infeasible = self.v.norm() - cfg.dt * problem->a_limit > problem->v_limit;

  // Every admissible command puts the next position within `reach` of y0 = y(0) and changes
  // the closing speed by at most dt a_limit; the distances are 1-Lipschitz and the braking term
  // is monotone in the closing speed, so these bound the slack this step can reach.
  const double c = problem->position_gain();
  const double reach = c * problem->a_limit;
  const double dv = cfg.dt * problem->a_limit;
  const double b = options.braking_decel;
  auto braking = [b](double s) { return b > 0.0 && s > 0.0 ? s * s / (2.0 * b) : 0.0; };
  const Vec3 y0 = problem->NextPosition(Vec3::Zero());
  const Vec3 ya = problem->NextPosition(nominal);
  const Vec3 va = self.v + cfg.dt * nominal;

  struct Candidate {
    double slack;  // at the nominal command, m
    CollisionConstraint constraint;
  };
  // Scratch kept per thread: this runs for every UAV step, allocation-free once warm.
  thread_local std::vector<Candidate> candidates;
  candidates.clear();
  const double range = options.sensing_range;
  // The observation's measure: the surface gap from the UAV's current position.
  auto visible = [&](const core::Entity& o) {
    return range == std::numeric_limits<double>::infinity() ||
           core::WorldView::SurfaceGap(o, core::WorldView::CentreDistance(o, self.p)) <= range;
  };
  const double decay = 1.0 - options.cbf_gamma;  // 0 in projection mode
  // CBF: the barrier now, h(x_t) = D(p) - T - B(s_t), raises the threshold by decay * h.
  auto barrier_now = [&](double distance_now, const Vec3& normal_now, const Vec3& velocity,
                         double threshold) {
    return distance_now - threshold - braking(-normal_now.dot(self.v - velocity));
  };
  // `d0`, `da`: distance at y0 and at y(a); k.normal and k.velocity set by the caller.
  auto consider = [&](CollisionConstraint k, double d0, double da) {
    const double s0 = -k.normal.dot(self.v - k.velocity);
    const double sa = -k.normal.dot(va - k.velocity);
    const double slack_a = da - k.threshold - braking(sa);
    const double best = d0 + reach - k.threshold - braking(s0 - dv);
    const double worst = d0 - reach - k.threshold - braking(s0 + dv);
    if (!(slack_a > 0.0)) check.safe = false;  // NaN reads as unsafe
    if (best < 0.0) check.provably_infeasible = true;
    if (!(worst >= options.nearby_slack)) {
      k.scale = c + (b > 0.0 ? cfg.dt * std::max(0.0, s0) / b : 0.0);
      // Largest curvature of D over the reachable positions (distance >= d0 - reach): sphere
      // 1/D; cylinder side 1/rho <= 1/r, rim max(1/d, 1/rho), cap 0. The braking term only
      // adds negative curvature.
      const double d_lo = d0 - reach;
      double eig = d_lo > 0.0 ? 1.0 / d_lo : std::numeric_limits<double>::infinity();
      if (!k.is_sphere()) eig = std::max(eig, geometry::MaxSurfaceCurvature(*k.shape));
      k.curvature_bound = c * c * eig / k.scale;
      candidates.push_back({slack_a, k});
    }
  };

  thread_local core::WorldView world;
  world.Reset(model);
  if (options.onboard_view) {
    world.UpdateAsSeenBy(state, uav);
  } else {
    world.Update(state);
  }
  // Spheres: the next centre predicted at constant velocity.
  auto sphere = [&](const core::Entity& o, core::CollisionKind kind) {
    if (!visible(o)) return;
    CollisionConstraint k;
    k.entity = kind;
    k.index = o.index;
    k.center = o.p + cfg.dt * o.v;
    k.velocity = o.v;
    k.threshold = o.threshold + options.margin;
    k.normal = (y0 - k.center).normalized();
    if (decay > 0.0) {
      const Vec3 offset = self.p - o.p;
      k.threshold += decay * barrier_now(offset.norm(), offset.normalized(), o.v, k.threshold);
    }
    consider(k, (y0 - k.center).norm(), (ya - k.center).norm());
  };
  for (const core::Entity& o : world.uavs()) {
    if (o.index != uav) sphere(o, core::CollisionKind::kUav);
  }
  for (const core::Entity& o : world.nces()) sphere(o, core::CollisionKind::kNce);
  for (const core::Entity& o : world.structure()) {
    if (!visible(o)) continue;
    CollisionConstraint k;
    k.entity = core::CollisionKind::kStructure;
    k.index = o.index;
    k.shape = o.shape;
    k.threshold = o.threshold + options.margin;
    const geometry::DistanceDerivatives at_y0 = geometry::SignedDistanceDerivatives(y0, *k.shape);
    k.normal = at_y0.gradient;
    if (decay > 0.0) {
      const geometry::DistanceDerivatives now = geometry::SignedDistanceDerivatives(self.p, *k.shape);
      k.threshold += decay * barrier_now(now.distance, now.gradient, Vec3::Zero(), k.threshold);
    }
    consider(k, at_y0.distance, geometry::SignedDistance(ya, *k.shape));
  }

  // Most violated first; NaN slacks sort first so that they reach the solver's checks.
  auto key = [](double s) { return std::isnan(s) ? -1e300 : s; };
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    return key(x.slack) < key(y.slack);
  });
  const int keep = std::min<int>(options.max_constraints, static_cast<int>(candidates.size()));
  for (int i = 0; i < keep; ++i) problem->constraints.push_back(candidates[i].constraint);
  return check;
}

bool ActionIsSafe(const core::Model& model, const core::EpisodeState& state, int uav,
                  const Vec3& action, double sensing_range, bool onboard_view) {
  const core::ScenarioConfig& cfg = model.config();
  const core::UavState& self = state.uavs[uav];
  if (!Finite(action)) return false;
  if (!(action.norm() <= cfg.a_max * (1.0 + kLimitTolerance))) return false;
  if (!((self.v + cfg.dt * action).norm() <= cfg.v_max * (1.0 + kLimitTolerance))) return false;
  // The simulator's own step, not the solver's model of it.
  const Vec3 y = core::IntegrateUav(cfg, self.p, self.v, action).p_next;
  thread_local core::WorldView world;
  world.Reset(model);
  if (onboard_view) {
    world.UpdateAsSeenBy(state, uav);
  } else {
    world.Update(state);
  }
  auto sensed = [&](const core::Entity& o) {
    return sensing_range == std::numeric_limits<double>::infinity() ||
           core::WorldView::SurfaceGap(o, core::WorldView::CentreDistance(o, self.p)) <=
               sensing_range;
  };
  for (const core::Entity& o : world.uavs()) {
    if (o.index == uav || !sensed(o)) continue;
    if (!((y - (o.p + cfg.dt * o.v)).norm() > o.threshold)) return false;
  }
  for (const core::Entity& o : world.nces()) {
    if (!sensed(o)) continue;
    if (!((y - (o.p + cfg.dt * o.v)).norm() > o.threshold)) return false;
  }
  if (sensing_range == std::numeric_limits<double>::infinity()) {
    double sd = 0.0;
    const core::Entity* nearest = world.NearestStructure(y, &sd);
    return sd > (nearest ? nearest->threshold : model.structure_threshold());
  }
  for (const core::Entity& o : world.structure()) {
    if (sensed(o) && !(geometry::SignedDistance(y, *o.shape) > o.threshold)) return false;
  }
  return true;
}

}  // namespace vp::safety
