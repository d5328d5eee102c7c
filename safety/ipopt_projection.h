#pragma once
/// Ipopt 3.11 for the general case of the safety projection (several active constraints).
/// Ipopt headers stay in the .cc file.
///
/// One Ipopt application per thread and per constraint count is built on first use and then
/// re-solved with ReOptimizeTNLP (same TNLP, same structure): building Ipopt's algorithm
/// objects costs more than solving a 3-variable problem. MUMPS is not thread-safe even across
/// instances (Fortran module state), so Ipopt solves are also serialised process-wide.

#include "safety/projection.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace vp::safety {

/// Every Ipopt ApplicationReturnStatus falls into one of these (MapIpoptStatus).
enum class SolverOutcome : std::uint8_t {
  kSolved,             ///< converged to tol
  kAcceptable,         ///< a point that Ipopt could not improve further (acceptable level, ...)
  kInfeasible,         ///< Ipopt converged to a point of local infeasibility
  kRestorationFailed,  ///< the feasibility restoration phase failed
  kIterationLimit,     ///< max_iter reached
  kTimeLimit,          ///< the per-solve wall-clock budget ran out (or Ipopt's max_cpu_time)
  kInvalidNumber,      ///< NaN/Inf in a function value or derivative
  kInternalError,      ///< everything else: options, linear solver, exceptions, memory
};
constexpr int kNumSolverOutcomes = 8;
const char* ToString(SolverOutcome outcome);

/// Ipopt's ApplicationReturnStatus (as int) to an outcome; `user_stop_was_timeout` tells what
/// a User_Requested_Stop meant (our intermediate callback only stops for the time budget).
SolverOutcome MapIpoptStatus(int application_return_status, bool user_stop_was_timeout = true);

/// Solver settings. Defaults measured on this problem (see safety_layer.h).
struct IpoptOptions {
  /// Per solve, wall clock (paper: 20 ms), checked by Ipopt's intermediate callback once per
  /// iteration, so a solve overruns it by at most one iteration. The one-off build of a
  /// thread's solver (first solve per constraint count, ~10-25 ms here) is not charged.
  double time_budget_ms = 20.0;
  /// Ipopt max_iter: the deterministic budget. Every converging solve on recorded hard states
  /// took <= 15 iterations; infeasible ones stop here at ~7-15 ms instead of at the wall clock.
  int max_iterations = 15;
  double tolerance = 1e-6;       ///< Ipopt tol (scaled constraints are in m/s^2)
  double constraint_tolerance = 1e-8;  ///< Ipopt constr_viol_tol and acceptable_constr_viol_tol
  std::string mu_strategy = "monotone";  ///< "monotone" or "adaptive"
  double mu_init = 1e-4;         ///< initial barrier parameter; small: the start is near optimal
  double bound_push = 1e-4;      ///< Ipopt bound_push / bound_frac for the slacks
  /// Further Ipopt options as (name, value) in ipopt.opt syntax, applied last (tests, tuning).
  std::vector<std::pair<std::string, std::string>> extra;
};

/// What one Ipopt call returned.
struct SolverResult {
  SolverOutcome outcome = SolverOutcome::kInternalError;
  bool has_point = false;   ///< `action` holds Ipopt's final iterate
  Vec3 action = Vec3::Zero();  ///< m/s^2
  int iterations = 0;
};

/// Solves `problem` from `start` (m/s^2) with exact first and second derivatives. Thread-safe:
/// each thread has its own solvers, and one solve runs at a time in the process. Throws
/// std::invalid_argument if Ipopt rejects `options`.
SolverResult SolveWithIpopt(const ProjectionProblem& problem, const Vec3& start,
                            const IpoptOptions& options);

}  // namespace vp::safety
