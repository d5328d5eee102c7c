#pragma once
/// One UAV's kinodynamic planning query through OMPL's control planners (RRT, SST, KPIECE1,
/// EST, PDST). OMPL headers stay inside planners/*.cc.
///
/// The problem (SPEC section 6): the state is (p, v, k) with p, v in R^3 and k the step index
/// from the plan start (space-time); the control is a constant acceleration a, |a| <= a_max,
/// held for a whole number of 0.1 s steps; the propagator is core::IntegrateUav itself, so a
/// plan is exactly what the simulator flies. Every propagation step is checked by the
/// SpaceTimeChecker (occupancy pre-check, closed-form verdict, dynamic obstacles at that step).
/// The goal is the simulator's success rule: |p - destination| <= eps_dis and |v| <= eps_spd.
/// Only exact solutions count: APPROXIMATE_SOLUTION is reported as a failure.
///
/// Determinism. OMPL's global seed (ompl::RNG::setSeed) only works before the first OMPL RNG
/// exists, so a process plans with one global seed, set once by EnsureOmplSeeded(). On top of
/// that every query seeds its planner and samplers locally from PlanRequest::seed, so a query's
/// random choices depend only on that seed. With max_iterations as the binding limit, results
/// are then identical on every run and machine; with a time budget they are not (the number of
/// iterations done in the budget depends on the machine and its load).

#include "planners/ompl_config.h"
#include "planners/ompl_world.h"

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace vp::planners {

/// Sets OMPL's process-wide seed once, before any OMPL object exists; later calls change
/// nothing. Returns the seed in force. Also quiets OMPL's console messages to warnings.
std::uint32_t EnsureOmplSeeded(std::uint32_t seed);

/// The margins of `config` in the checker's form (ramp in steps of the model's dt).
Margins MarginsOf(const core::Model& model, const OmplConfig& config);

struct PlanRequest {
  Vec3 p = Vec3::Zero();     ///< start position, m
  Vec3 v = Vec3::Zero();     ///< start velocity, m/s
  int start_step = 0;        ///< absolute step of the start state
  int max_steps = 400;       ///< longest plan, steps (plan horizon and episode end)
  core::Mission mission;     ///< destination (goal) and pad (route)
  DynamicObstacles obstacles;
  std::uint64_t seed = 0;    ///< seeds every random choice of this query
  double time_budget_s = 0.08;      ///< wall clock, s, > 0
  std::int64_t max_iterations = 0;  ///< planner iterations, 0 = no cap
};

enum class PlanStatus : std::uint8_t {
  kSolved,        ///< exact solution: the trajectory ends in the goal region
  kApproximate,   ///< the planner only got close (counted as a failure)
  kNoSolution,    ///< budget or iterations ran out
  kInvalidStart,  ///< the start state violates the simulator's collision rule or bounds
  kInvalidGoal,   ///< the destination itself is unreachable (inside a margin, outside the airspace)
  kError,         ///< the planner threw, or its path failed the replay check
};
const char* ToString(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::kError;
  Trajectory trajectory;        ///< set for kSolved only
  double time_s = 0.0;          ///< wall clock of the whole query, s
  std::int64_t iterations = 0;  ///< planner loop iterations
  std::string message;          ///< what went wrong, for failures
  bool solved() const { return status == PlanStatus::kSolved; }
};

/// Plans one UAV at a time; owns the occupancy tree and the validity rule. Not thread-safe.
class KinodynamicPlanner {
 public:
  /// Validates `config` (io::ConfigError) and builds the occupancy tree; `model` must outlive this.
  KinodynamicPlanner(const core::Model& model, const OmplConfig& config);
  ~KinodynamicPlanner();
  KinodynamicPlanner(const KinodynamicPlanner&) = delete;
  KinodynamicPlanner& operator=(const KinodynamicPlanner&) = delete;

  const OmplConfig& config() const;
  const SpaceTimeChecker& checker() const;
  /// Solves one query. Never throws for planning trouble: failures are statuses, and an
  /// exception inside OMPL becomes kError with its message.
  PlanResult Plan(const PlanRequest& request);

  /// Test hook: propagates (p, v) under constant `a` for `steps` steps through OMPL
  /// (ompl::control::SpaceInformation::propagate with this planner's StatePropagator) and
  /// returns the (p, v) after each step.
  std::vector<std::pair<Vec3, Vec3>> PropagateWithOmpl(const Vec3& p, const Vec3& v,
                                                       const Vec3& a, int steps);
  /// Test hook: OMPL's StateValidityChecker verdict on (p, v) at plan step k of `request`.
  bool OmplStateValid(const PlanRequest& request, const Vec3& p, const Vec3& v, int k);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vp::planners
