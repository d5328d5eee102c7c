#pragma once
/// The paper's safety projection layer (eq. 10-11, SPEC section 5) as a Controller that wraps
/// any other controller: the inner controller commands, then every active UAV's command is
/// projected onto the set of safe commands for this step (projection.h) before the simulator
/// sees it.
///
/// Per UAV step, cheapest first:
///   1. nominal check (analytic): the command is safe -> unchanged, no solver call;
///   2. infeasibility certificate (analytic): some constraint cannot hold for any admissible
///      command -> fallback, no solver call;
///   3. certified active-set solve (analytic, projection.h): one or two collision constraints
///      plus limits held active, KKT point by Newton, accepted only with a proof that it is
///      the global optimum (multipliers, feasibility, convex Lagrangian on the a_max ball);
///      if none is found, a pairwise infeasibility certificate (weak duality) may still spare
///      the solver call;
///   4. Ipopt for everything else, from the most feasible candidate met in step 3;
/// and every action that did not come out of step 1 is re-checked by ActionIsSafe() before use
/// (from Ipopt only converged points: past its iteration or time budget the fallback applies).
/// Whatever found no safe action takes the fallback: `nominal` (the paper: apply the original
/// action) or `brake` (decelerate along the current velocity within a_max).

#include "core/controller.h"
#include "safety/ipopt_projection.h"
#include "safety/projection.h"

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vp::safety {

/// What to apply when no safe action was found (`fallback=nominal|brake`, names declared with
/// the other settings in safety_spec.cc).
enum class FallbackMode : std::uint8_t {
  kNominal,  ///< the inner controller's command, unchanged (paper)
  kBrake,    ///< -v/|v| min(a_max, |v|/dt): stop along the current velocity
};

/// Which constraint the layer enforces on the next state.
enum class SafetyMode : std::uint8_t {
  kProjection,  ///< "ipopt": the paper's projection, h(x_{t+1}) >= 0 (problem.cbf_gamma = 1)
  kCbf,         ///< "cbf": discrete-time CBF, h(x_{t+1}) >= (1 - gamma) h(x_t)
};
const char* ToString(SafetyMode mode);

/// Every setting of the layer, with the defaults used for the paper scenario. The settable
/// fields, their units and bounds are declared once in safety_spec.cc.
struct SafetyConfig {
  SafetyMode mode = SafetyMode::kProjection;
  /// Surface distance within which the layer knows other entities, m; empty: what the wrapped
  /// controller senses (Controller::SensingRange), infinity: the whole airspace. Overrides
  /// problem.sensing_range, which the layer sets per step.
  std::optional<double> sensing_range;
  ProblemOptions problem;   ///< margins and which entities are constrained
  IpoptOptions ipopt;       ///< solver settings and the 20 ms per-solve budget
  FallbackMode fallback = FallbackMode::kNominal;
  /// Step 3 above (with its pairwise certificate); false sends every unsafe step that is not
  /// certified infeasible by step 2 to Ipopt.
  bool analytic_projection = true;
  /// Most collision constraints an analytic active set may hold (1: single active constraint
  /// plus limits; 2: also pairs). More active constraints always go to Ipopt.
  int analytic_collision_rows = 2;
  /// Throws io::ConfigError naming the field and value of the first bad setting.
  void Validate() const;
};

/// How one UAV step was handled.
enum class ProjectionPath : std::uint8_t {
  kNominalSafe,     ///< the command was safe as it was
  kAnalytic,        ///< a certified global optimum from the active-set solve (step 3)
  kIpopt,           ///< Ipopt was called (its result may still have been rejected)
  kCertifiedInfeasible,  ///< proven: no admissible command is safe (step 2 or 3); no solver
  kNonFinite,       ///< NaN/Inf command passed through (the simulator counts and hovers)
};
constexpr int kNumProjectionPaths = 5;
const char* ToString(ProjectionPath path);

/// The result of projecting one UAV's command.
struct ProjectionOutcome {
  Vec3 action = Vec3::Zero();  ///< what to apply, m/s^2
  ProjectionPath path = ProjectionPath::kNominalSafe;
  bool fallback = false;       ///< no safe action found: `action` is the fallback's
  bool has_solver_outcome = false;
  SolverOutcome solver_outcome = SolverOutcome::kSolved;  ///< if has_solver_outcome
  bool recheck_failed = false;  ///< Ipopt converged to a point that failed ActionIsSafe()
  int iterations = 0;           ///< Ipopt iterations
  double latency_ms = 0.0;      ///< wall time of the whole projection of this UAV step
};

/// Counters over all projected UAV steps (summary.json `safety_stats`).
struct SafetyStats {
  std::int64_t uav_steps = 0;
  std::array<std::int64_t, kNumProjectionPaths> paths{};
  std::array<std::int64_t, kNumSolverOutcomes> solver_outcomes{};
  /// Fallback steps for which no safe command exists: certified, or Ipopt reported infeasible
  /// or restoration failed.
  std::int64_t infeasible = 0;
  std::int64_t fallbacks = 0;    ///< every step that applied the fallback (infeasible or not)
  std::int64_t recheck_failures = 0;
  std::int64_t modified = 0;     ///< applied action differs from the command
  std::int64_t ipopt_iterations = 0;
  int max_ipopt_iterations = 0;
  std::vector<float> latency_ms;         ///< every UAV step
  std::vector<float> solver_latency_ms;  ///< steps with an Ipopt call
  std::int64_t solver_calls() const { return paths[static_cast<int>(ProjectionPath::kIpopt)]; }
  /// Adds the figures under the keys of the issue (uav_steps, solver_calls, ...).
  void WriteJson(nlohmann::json* out) const;
};

class SafetyLayer : public core::Controller {
 public:
  /// Wraps `inner` (owned). Throws io::ConfigError for a bad `config`.
  SafetyLayer(std::unique_ptr<core::Controller> inner, SafetyConfig config = {});

  std::string name() const override { return inner_->name(); }
  /// The layer runs at the edge server: its commands cross the edge link. It knows no more than
  /// the controller it wraps: around an onboard controller it projects against the other
  /// entities as that UAV last heard of them (ProblemOptions::onboard_view).
  core::Placement placement() const override { return core::Placement::kEdge; }
  double SensingRange(const core::Model& model) const override {
    return inner_->SensingRange(model);
  }
  /// The inner controller's, plus what the layer itself reads.
  std::string Information(const core::Model& model) const override;
  /// The sensing range the layer uses with `model`, m.
  double LayerSensingRange(const core::Model& model) const {
    return config_.sensing_range ? *config_.sensing_range : inner_->SensingRange(model);
  }
  const SafetyConfig& config() const { return config_; }
  void BeginEpisode(const core::Model& model, const core::EpisodeState& state) override;
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<Vec3>* actions) override;
  void EndEpisode(const core::Model& model, const core::EpisodeState& state) override;
  /// The inner controller's figures plus `safety_stats` (SafetyStats::WriteJson).
  void WriteStats(nlohmann::json* stats) const override;
  /// The inner controller's annotation, plus `"safety": {"a_nominal": [x, y, z] (m/s^2, the
  /// inner controller's command), "path": ToString(ProjectionPath), "fallback": bool}` when the
  /// last Act() applied another command to `uav` (the steps counted in stats().modified).
  void DescribeLastStep(int uav, nlohmann::json* record) const override;

  /// Projects the command `nominal` of UAV `uav` of `state` and counts it in stats().
  ProjectionOutcome Project(const core::Model& model, const core::EpisodeState& state, int uav,
                            const Vec3& nominal);

  const SafetyStats& stats() const { return stats_; }

 private:
  ProjectionOutcome ProjectUncounted(const core::Model& model, const core::EpisodeState& state,
                                     int uav, const Vec3& nominal);
  void Count(const ProjectionOutcome& outcome, const Vec3& nominal);

  std::unique_ptr<core::Controller> inner_;
  SafetyConfig config_;
  SafetyStats stats_;
  ProjectionProblem problem_;  // reused: no allocation in steady state
  std::vector<Vec3> last_solution_;   // per UAV: Ipopt's last accepted action (a start point)
  std::vector<std::uint8_t> has_last_solution_;
  struct Intervention {  // what the last Act() did to one UAV's command
    bool changed = false;
    Vec3 nominal = Vec3::Zero();
    ProjectionPath path = ProjectionPath::kNominalSafe;
    bool fallback = false;
  };
  std::vector<Intervention> last_act_;  // per UAV, for DescribeLastStep()
};

}  // namespace vp::safety
