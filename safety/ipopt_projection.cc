#include "safety/ipopt_projection.h"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace vp::safety {
namespace {

using Clock = std::chrono::steady_clock;
using Ipopt::Index;
using Ipopt::Number;

// Ipopt reads bounds at or beyond +-1e19 as infinite (nlp_upper_bound_inf).
constexpr Number kInfinity = 2e19;

// The projection NLP over ã in R^3; every constraint row is g >= 0 (projection.h).
class ProjectionNlp : public Ipopt::TNLP {
 public:
  /// `budget` counts from `t0`, or with `charge_setup == false` from the first iteration (the
  /// first solve of an application also builds Ipopt's algorithm objects, once per thread).
  void Set(const ProjectionProblem* problem, const Vec3& start, Clock::time_point t0,
           Clock::duration budget, bool charge_setup) {
    problem_ = problem;
    start_ = start;
    budget_ = budget;
    charge_setup_ = charge_setup;
    deadline_ = t0 + budget;
    timed_out_ = false;
    has_point_ = false;
    iterations_ = 0;
  }
  bool timed_out() const { return timed_out_; }
  bool has_point() const { return has_point_; }
  const Vec3& solution() const { return solution_; }
  int iterations() const { return iterations_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 3;
    m = problem_->num_constraints();
    nnz_jac_g = 3 * m;  // dense rows
    nnz_h_lag = 6;      // dense lower triangle
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -kInfinity;
      x_u[i] = kInfinity;
    }
    for (Index j = 0; j < m; ++j) {
      g_l[j] = 0.0;
      g_u[j] = kInfinity;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L,
                          Number* z_U, Index m, bool init_lambda, Number* lambda) override {
    // Ipopt asks for multipliers only with warm_start_init_point, which stays off: those of
    // the previous problem (other neighbours, other constraints) are no better than zero.
    for (int i = 0; i < 3; ++i) x[i] = start_[i];
    if (init_z) {
      std::fill(z_L, z_L + n, 0.0);
      std::fill(z_U, z_U + n, 0.0);
    }
    if (init_lambda) std::fill(lambda, lambda + m, 0.0);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override {
    obj_value = (Vec3(x[0], x[1], x[2]) - problem_->nominal).squaredNorm();
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override {
    const Vec3 g = 2.0 * (Vec3(x[0], x[1], x[2]) - problem_->nominal);
    for (int i = 0; i < 3; ++i) grad_f[i] = g[i];
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override {
    const Vec3 a(x[0], x[1], x[2]);
    for (Index j = 0; j < m; ++j) g[j] = EvaluateConstraint(*problem_, j, a, false).value;
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* i_row,
                  Index* j_col, Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele_jac; ++k) {
        i_row[k] = k / 3;
        j_col[k] = k % 3;
      }
      return true;
    }
    const Vec3 a(x[0], x[1], x[2]);
    for (Index j = 0; j < m; ++j) {
      const Vec3 grad = EvaluateConstraint(*problem_, j, a, false).gradient;
      for (int i = 0; i < 3; ++i) values[3 * j + i] = grad[i];
    }
    return true;
  }

  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* i_row, Index* j_col,
              Number* values) override {
    static constexpr int kRow[6] = {0, 1, 1, 2, 2, 2};
    static constexpr int kCol[6] = {0, 0, 1, 0, 1, 2};
    if (values == nullptr) {
      for (int k = 0; k < 6; ++k) {
        i_row[k] = kRow[k];
        j_col[k] = kCol[k];
      }
      return true;
    }
    const Vec3 a(x[0], x[1], x[2]);
    Mat3 h = 2.0 * obj_factor * Mat3::Identity();
    for (Index j = 0; j < m; ++j) {
      if (lambda[j] != 0.0) h += lambda[j] * EvaluateConstraint(*problem_, j, a, true).hessian;
    }
    for (int k = 0; k < 6; ++k) values[k] = h(kRow[k], kCol[k]);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    solution_ = Vec3(x[0], x[1], x[2]);
    has_point_ = true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value,
                             Number inf_pr, Number inf_du, Number mu, Number d_norm,
                             Number regularization_size, Number alpha_du, Number alpha_pr,
                             Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    // Ipopt 3.11 has no wall-time limit: stop between iterations once the budget is spent.
    iterations_ = iter;
    const Clock::time_point now = Clock::now();
    if (iter == 0 && !charge_setup_) deadline_ = now + budget_;
    if (now > deadline_) {
      timed_out_ = true;
      return false;
    }
    return true;
  }

 private:
  const ProjectionProblem* problem_ = nullptr;
  Vec3 start_ = Vec3::Zero();
  Vec3 solution_ = Vec3::Zero();
  Clock::duration budget_{};
  bool charge_setup_ = true;
  Clock::time_point deadline_;
  bool timed_out_ = false;
  bool has_point_ = false;
  int iterations_ = 0;
};

// The Ipopt options file text of `options`; also the key under which solvers are cached.
std::string OptionsText(const IpoptOptions& options) {
  auto number = [](double x) {
    std::ostringstream os;
    os.precision(17);
    os << x;
    return os.str();
  };
  std::vector<std::pair<std::string, std::string>> list = {
      {"print_level", "0"},
      {"sb", "yes"},
      {"tol", number(options.tolerance)},
      {"constr_viol_tol", number(options.constraint_tolerance)},
      {"acceptable_constr_viol_tol", number(options.constraint_tolerance)},
      {"max_iter", std::to_string(options.max_iterations)},
      // No max_cpu_time: Ipopt 3.11.9 starts its CPU clock once per application
      // (IpoptData::Initialize keeps cpu_time_start), so after ReOptimizeTNLP it would count
      // from the first solve ever. The budget is the intermediate callback's wall clock.
      {"mu_strategy", options.mu_strategy},
      {"mu_init", number(options.mu_init)},
      {"bound_push", number(options.bound_push)},
      {"bound_frac", number(options.bound_push)},
      // The Hessian changes with ã (cylinder curvature, multipliers), so no hessian_constant;
      // there are no equality constraints for jac_c_constant to speed up.
      {"hessian_constant", "no"},
      // Constraints are scaled by hand to m/s^2; gradient-based scaling only costs time.
      {"nlp_scaling_method", "none"},
      // Each MUMPS call costs ~0.2 ms here whatever the matrix size (MUMPS 5.5 bookkeeping),
      // so every avoided factorisation counts: no least-squares multiplier estimate at the
      // start, iterative refinement only when the residual asks for it.
      {"constr_mult_init_max", "0"},
      {"min_refinement_steps", "0"},
      // MUMPS allocates its estimate times (1 + percent/100) per factorisation; the default
      // 1000 % made heap growth and page faults the largest cost of a solve.
      {"mumps_mem_percent", "5"},
  };
  // An options stream may not set a name twice: `extra` replaces defaults of the same name.
  for (const auto& [name, value] : options.extra) {
    auto same = [&name = name](const auto& entry) { return entry.first == name; };
    list.erase(std::remove_if(list.begin(), list.end(), same), list.end());
    list.emplace_back(name, value);
  }
  std::string text;
  for (const auto& [name, value] : list) text += name + " " + value + "\n";
  return text;
}

// MUMPS keeps Fortran module state (DMUMPS_LOAD's arrays among others) that factorisations in
// two instances at once corrupt: here "Attempt to DEALLOCATE unallocated 'load_flops'" with
// one instance per thread. So whatever may run MUMPS (solves, building and destroying
// instances) holds this process-wide lock; the analytic paths still run in parallel.
std::mutex& MumpsMutex() {
  static std::mutex mutex;
  return mutex;
}

// Ipopt objects of one thread: one application and TNLP per constraint count m, so that every
// solve after the first is a ReOptimizeTNLP of an unchanged structure.
struct Slot {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<ProjectionNlp> nlp;
  bool optimized = false;
};
struct ThreadSolvers {
  std::string options_text;
  std::vector<Slot> slots;
  ~ThreadSolvers() {
    std::lock_guard<std::mutex> lock(MumpsMutex());
    slots.clear();
  }
};

// Caller holds MumpsMutex().
Slot& GetSlot(int m, const std::string& options_text) {
  thread_local ThreadSolvers solvers;
  if (solvers.options_text != options_text) {
    solvers.slots.clear();
    solvers.options_text = options_text;
  }
  if (static_cast<int>(solvers.slots.size()) <= m) solvers.slots.resize(m + 1);
  Slot& slot = solvers.slots[m];
  if (Ipopt::IsNull(slot.app)) {
    slot.app = IpoptApplicationFactory();
    // Initialize(istream) rather than Initialize(): no ipopt.opt is read from the working dir.
    std::istringstream is(options_text);
    if (slot.app->Initialize(is) != Ipopt::Solve_Succeeded) {
      slot.app = nullptr;
      throw std::invalid_argument("safety layer: Ipopt rejected its options:\n" + options_text);
    }
    slot.nlp = new ProjectionNlp;
    slot.optimized = false;
  }
  return slot;
}

// Statuses after which the application may hold no usable algorithm object.
bool BreaksApplication(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Invalid_Option:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
      return true;
    default:
      return false;
  }
}

}  // namespace

const char* ToString(SolverOutcome outcome) {
  switch (outcome) {
    case SolverOutcome::kSolved: return "solved";
    case SolverOutcome::kAcceptable: return "acceptable";
    case SolverOutcome::kInfeasible: return "infeasible";
    case SolverOutcome::kRestorationFailed: return "restoration_failed";
    case SolverOutcome::kIterationLimit: return "iteration_limit";
    case SolverOutcome::kTimeLimit: return "time_limit";
    case SolverOutcome::kInvalidNumber: return "invalid_number";
    case SolverOutcome::kInternalError: return "internal_error";
  }
  return "?";
}

SolverOutcome MapIpoptStatus(int status, bool user_stop_was_timeout) {
  switch (static_cast<Ipopt::ApplicationReturnStatus>(status)) {
    case Ipopt::Solve_Succeeded:
      return SolverOutcome::kSolved;
    case Ipopt::Solved_To_Acceptable_Level:
    // Ipopt returns its last iterate; the re-check decides whether it is used.
    case Ipopt::Search_Direction_Becomes_Too_Small:
    // Unreachable: only for square problems (n equality constraints), and this one has none.
    case Ipopt::Feasible_Point_Found:
      return SolverOutcome::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return SolverOutcome::kInfeasible;
    case Ipopt::Restoration_Failed:
      return SolverOutcome::kRestorationFailed;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolverOutcome::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolverOutcome::kTimeLimit;
    case Ipopt::User_Requested_Stop:
      // Our intermediate callback stops only for the time budget.
      return user_stop_was_timeout ? SolverOutcome::kTimeLimit : SolverOutcome::kInternalError;
    case Ipopt::Invalid_Number_Detected:
      return SolverOutcome::kInvalidNumber;
    // Unreachable in practice: the objective is coercive and every constraint is bounded on
    // bounded sets, so iterates cannot pass diverging_iterates_tol (1e20).
    case Ipopt::Diverging_Iterates:
    // Unreachable: no equality constraints (degrees of freedom), and the TNLP always answers
    // with consistent bounds (problem definition).
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
    // Reachable through options the build cannot honour (e.g. linear_solver ma27: no HSL).
    case Ipopt::Invalid_Option:
    // Linear solver failure beyond Ipopt's inertia correction; exceptions; out of memory.
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
      return SolverOutcome::kInternalError;
  }
  return SolverOutcome::kInternalError;
}

SolverResult SolveWithIpopt(const ProjectionProblem& problem, const Vec3& start,
                            const IpoptOptions& options) {
  // The budget is a response time: waiting for another thread's solve counts.
  const auto t0 = Clock::now();
  std::lock_guard<std::mutex> lock(MumpsMutex());
  Slot& slot = GetSlot(problem.num_constraints(), OptionsText(options));
  const auto budget = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double, std::milli>(options.time_budget_ms));
  slot.nlp->Set(&problem, start, t0, budget, slot.optimized);

  Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
  try {
    status = slot.optimized ? slot.app->ReOptimizeTNLP(slot.nlp) : slot.app->OptimizeTNLP(slot.nlp);
  } catch (...) {
    // ReOptimize's own precondition checks throw instead of returning a status.
    status = Ipopt::Internal_Error;
  }
  SolverResult out;
  out.outcome = MapIpoptStatus(status, slot.nlp->timed_out());
  out.has_point = slot.nlp->has_point();
  out.action = slot.nlp->solution();
  out.iterations = slot.nlp->iterations();
  if (BreaksApplication(status)) {
    slot = Slot{};  // rebuilt on next use
  } else {
    slot.optimized = true;
  }
  return out;
}

}  // namespace vp::safety
