#pragma once
/// The safety projection of one UAV step (paper eq. 10-11, SPEC section 5) as a small NLP in the
/// commanded acceleration ã (m/s^2, world frame):
///
///   min |ã - a|^2   s.t.  at y(ã) = p + dt v + dt^2/2 ã  (the position after this step)
///                         D_k(y) >= T_k + B_k(ã)        every nearby UAV, NCE, component k
///                         |ã| <= a_max,  |v + dt ã| <= v_max
///
/// D_k is the centre distance to a sphere (UAV or NCE, its next centre predicted at constant
/// velocity from its observed state) or the exact closed-form capped-cylinder signed distance
/// of the geometry kernel; T_k = r_i + r_k + delta (spheres) or r_i + delta (components), plus
/// a small margin. B_k is 0 in the paper's constraint (braking_decel = 0). With a braking
/// deceleration b > 0 it is the braking distance of the closing speed after this step,
///   B_k(ã) = max(0, s_k)^2 / (2 b),  s_k = -n_k . (v + dt ã - u_k),
/// with n_k the unit normal from entity k towards the UAV at y(0) and u_k the entity's velocity:
/// the next position must leave room to stop. Without it the constraint can only act in the
/// last step before contact, where dt^2/2 a_max = 5 mm of authority rarely suffices. Other
/// UAVs are assumed not to brake (assuming that they do measured worse: a UAV in fallback
/// does not).
///
/// Control-barrier-function mode (cbf_gamma < 1): with the barrier h = D - T - B (B the braking
/// term at the current velocity, 0 when b = 0), the discrete-time CBF condition
///   h(x_{t+1}) >= (1 - gamma) h(x_t)
/// replaces h(x_{t+1}) >= 0. h(x_t) is a constant of the step, so the condition is the same
/// constraint with T_k raised by (1 - gamma) h_k(x_t): every solver path below applies as it
/// is. gamma = 1 is the projection above.
///
/// Only entities within `sensing_range` (surface distance from the UAV's current position, the
/// observation's measure) are constrained or re-checked: the layer knows what the controller
/// it wraps can sense, no more.
///
/// Every constraint is written as g(ã) >= 0 and scaled to acceleration units (m/s^2), so that
/// all gradients are O(1). This header holds the model, its exact first and second
/// derivatives, the analytic parts (is the nominal command safe? provably infeasible? a
/// certified optimum for a small active set?) and the independent re-check. Ipopt is behind
/// ipopt_projection.h.

#include "core/scenario.h"
#include "core/state.h"
#include "geometry/shape.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

namespace vp::safety {

using core::Vec3;
using Mat3 = Eigen::Matrix3d;

/// One collision constraint on the UAV's predicted next position.
struct CollisionConstraint {
  core::CollisionKind entity = core::CollisionKind::kNone;  ///< kUav, kNce or kStructure
  int index = -1;                         ///< UAV, NCE or component index
  Vec3 center = Vec3::Zero();             ///< spheres: predicted next centre of the entity, m
  const geometry::Shape* shape = nullptr;  ///< structure components (owned by the model)
  double threshold = 0.0;  ///< T_k: required centre distance or signed distance, m
  Vec3 normal = Vec3::Zero();    ///< n_k: unit, from the entity towards y(0)
  Vec3 velocity = Vec3::Zero();  ///< u_k: entity velocity, m/s (components: 0)
  double scale = 1.0;  ///< m per (m/s^2): |dg/dã| of the unscaled constraint at ã = 0
  /// Upper bound on the largest eigenvalue of the scaled constraint's Hessian over all
  /// |ã| <= a_limit (+inf if the reachable positions touch the solid), 1/(m/s^2).
  double curvature_bound = 0.0;
  bool is_sphere() const { return shape == nullptr; }
};

/// The data of one projection; built by BuildProblem, read by every solver path.
struct ProjectionProblem {
  Vec3 nominal = Vec3::Zero();  ///< a, the inner controller's command, m/s^2
  Vec3 p = Vec3::Zero();        ///< UAV position, m
  Vec3 v = Vec3::Zero();        ///< UAV velocity, m/s
  double dt = 0.1;              ///< s
  double a_limit = 1.0;         ///< |ã| bound used by the solver (a_max shrunk slightly), m/s^2
  double v_limit = 1.0;         ///< |v + dt ã| bound used by the solver, m/s
  double braking_decel = 0.0;   ///< b of the braking term, m/s^2; 0: no braking term
  std::vector<CollisionConstraint> constraints;  ///< nearby entities only, most violated first

  /// dt^2 / 2: metres of next position per m/s^2 of command.
  double position_gain() const { return 0.5 * dt * dt; }
  /// y(ã) = p + dt v + dt^2/2 ã: the position after this step if no limit clips ã, m.
  Vec3 NextPosition(const Vec3& a) const { return p + dt * v + position_gain() * a; }
  /// Number of NLP constraints: the two limits plus the collision constraints.
  int num_constraints() const { return 2 + static_cast<int>(constraints.size()); }
};

/// A scaled constraint g(ã) >= 0 (m/s^2) with its exact derivatives with respect to ã.
struct ConstraintValue {
  double value = 0.0;
  Vec3 gradient = Vec3::Zero();
  Mat3 hessian = Mat3::Zero();
};

/// Constraint `row` of the NLP at ã: row 0 is the acceleration limit, row 1 the speed limit,
/// row 2 + k collision constraint k. With `hessian == false` the Hessian is left zero.
ConstraintValue EvaluateConstraint(const ProjectionProblem& problem, int row, const Vec3& a,
                                   bool hessian);

/// Scaled constraint values (m/s^2) down to -kFeasibilityTolerance count as satisfied: 5e-12 m
/// of position, far inside the collision margin; only rounding at an active constraint.
constexpr double kFeasibilityTolerance = 1e-9;

/// Tunables of the analytic part; SafetyConfig carries them.
struct ProblemOptions {
  double margin = 0.01;         ///< m added to every threshold (covers prediction error)
  /// b, m/s^2: > 0 adds the braking distance of the closing speed to every threshold;
  /// 0 is the paper's next-position constraint alone.
  double braking_decel = 0.0;
  /// m: an entity is constrained if some admissible command could bring its slack (distance
  /// minus threshold) below this; entities farther away cannot become active this step.
  double nearby_slack = 0.02;
  int max_constraints = 6;      ///< at most this many collision constraints, smallest slack first
  double limit_shrink = 1e-6;   ///< relative: the solver's limits are a_max (1 - shrink) etc.
  /// Entities whose surface distance from the UAV exceeds this are unknown to the layer, m
  /// (infinity: every entity of the airspace).
  double sensing_range = std::numeric_limits<double>::infinity();
  /// true: the other UAVs and NCEs as UAV `uav` last heard of them over the edge link
  /// (core::WorldView::UpdateAsSeenBy, what an onboard controller knows); false: as they are.
  bool onboard_view = false;
  /// gamma of the CBF condition, (0, 1]; 1: the plain next-step constraint (projection mode).
  double cbf_gamma = 1.0;
};

/// What the analytic check of the nominal action found.
struct NominalCheck {
  bool safe = false;                ///< every constraint (all entities, with margin) holds
  bool provably_infeasible = false; ///< some constraint cannot hold for any |ã| <= a_max
};

/// Builds the problem of UAV `uav` of `state` with nominal command `nominal` and checks the
/// nominal action against every entity (not only the nearby ones) on the way.
NominalCheck BuildProblem(const core::Model& model, const core::EpisodeState& state, int uav,
                          const Vec3& nominal, const ProblemOptions& options,
                          ProjectionProblem* problem);

/// Smallest scaled constraint value of `problem` at ã (>= 0: feasible for the NLP).
double MinConstraint(const ProjectionProblem& problem, const Vec3& a);

/// Certified optimum for a guess of the active set: Newton on the KKT conditions with the
/// rows `active` (at most 3) held at g = 0, then a global-optimality certificate:
///   every multiplier mu_j >= 0, every constraint of the problem satisfied, and the Lagrangian
///   l(ã) = |ã - a|^2 - sum_j mu_j g_j(ã) convex on the ball |ã| <= a_limit, which holds when
///   2 + sum_{limits} mu_j kappa_j - sum_{collisions} mu_j M_j >= 0
/// (kappa: the limits' constant curvature, M: CollisionConstraint::curvature_bound). Then every
/// feasible ã has |ã - a|^2 >= l(ã) >= l(ã*) = |ã* - a|^2: ã* is the global optimum of the
/// whole problem. Returns false (and, if converged, the uncertified point in `*a`) otherwise.
bool SolveActiveSet(const ProjectionProblem& problem, const int* active, int count, Vec3* a);

/// Primal active-set search over SolveActiveSet: start from a violated constraint, add the most
/// violated constraint at the candidate, drop one with a negative multiplier; at most
/// `max_collision_rows` collision constraints (and the limits) in a set. Returns true with a
/// certified global optimum in `*a`; otherwise false with the most feasible candidate met in
/// `*start` (left as is if none is more feasible), which is where Ipopt starts.
bool CertifiedProjection(const ProjectionProblem& problem, int max_collision_rows, Vec3* a,
                         Vec3* start);

/// Weak-duality certificate that two collision constraints cannot hold together: for some
/// t in [0, 1], max over |ã| <= a_limit of (1 - t) g_i(ã) + t g_j(ã) < 0, bounded above with
/// g(ã) <= g(0) + grad g(0).ã + M/2 |ã|^2 (M: curvature_bound). True if some pair is proven
/// infeasible; catches what the per-constraint bound of BuildProblem misses.
bool ProvablyInfeasiblePair(const ProjectionProblem& problem);

/// Independent re-check of an action before it is applied: the simulator's own integrator gives
/// the next position, every UAV, NCE and component within `sensing_range` is checked with the
/// plain collision thresholds (no margin, strict), and |ã|, |v + dt ã| against a_max, v_max
/// (1e-9 relative); `onboard_view` as in ProblemOptions.
bool ActionIsSafe(const core::Model& model, const core::EpisodeState& state, int uav,
                  const Vec3& action,
                  double sensing_range = std::numeric_limits<double>::infinity(),
                  bool onboard_view = false);

}  // namespace vp::safety
