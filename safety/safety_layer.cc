#include "safety/safety_layer.h"

#include "safety/safety_spec.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace vp::safety {
namespace {

using Clock = std::chrono::steady_clock;

Vec3 Brake(const core::ScenarioConfig& cfg, const Vec3& v) {
  const double speed = v.norm();
  if (speed == 0.0) return Vec3::Zero();
  return -v / speed * std::min(cfg.a_max, speed / cfg.dt);
}

// Shrinks a command into the acceleration ball, then the speed ball: a start point for Ipopt
// (need not be feasible).
Vec3 ClipToLimits(const ProjectionProblem& problem, const Vec3& a) {
  Vec3 x = a;
  const double n = x.norm();
  if (n > problem.a_limit) x *= problem.a_limit / n;
  const Vec3 w = problem.v + problem.dt * x;
  const double s = w.norm();
  if (s > problem.v_limit) x = (w * (problem.v_limit / s) - problem.v) / problem.dt;
  return x;
}

double Quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

nlohmann::json Latency(const std::vector<float>& v) {
  double sum = 0.0;
  for (float x : v) sum += x;
  return {{"count", v.size()},
          {"mean", v.empty() ? 0.0 : sum / v.size()},
          {"p50", Quantile(v, 0.5)},
          {"p99", Quantile(v, 0.99)},
          {"max", v.empty() ? 0.0 : double(*std::max_element(v.begin(), v.end()))}};
}

}  // namespace

const char* ToString(ProjectionPath path) {
  switch (path) {
    case ProjectionPath::kNominalSafe: return "nominal_safe";
    case ProjectionPath::kAnalytic: return "analytic";
    case ProjectionPath::kIpopt: return "ipopt";
    case ProjectionPath::kCertifiedInfeasible: return "certified_infeasible";
    case ProjectionPath::kNonFinite: return "non_finite";
  }
  return "?";
}

const char* ToString(SafetyMode mode) {
  return mode == SafetyMode::kProjection ? "ipopt" : "cbf";
}

void SafetyStats::WriteJson(nlohmann::json* out) const {
  nlohmann::json& j = *out;
  const std::int64_t unsafe = uav_steps - paths[static_cast<int>(ProjectionPath::kNominalSafe)] -
                              paths[static_cast<int>(ProjectionPath::kNonFinite)];
  const double n = uav_steps > 0 ? double(uav_steps) : 1.0;
  j["uav_steps"] = uav_steps;
  j["solver_calls"] = solver_calls();
  j["projected_fraction"] = unsafe / n;  // nominal command unsafe: projected or fallback
  j["solver_call_fraction"] = solver_calls() / n;
  j["infeasible"] = infeasible;
  j["fallbacks"] = fallbacks;
  j["recheck_failures"] = recheck_failures;
  j["modified_actions"] = modified;
  nlohmann::json& p = j["paths"];
  for (int i = 0; i < kNumProjectionPaths; ++i) p[ToString(ProjectionPath(i))] = paths[i];
  nlohmann::json& s = j["solver_status"];
  for (int i = 0; i < kNumSolverOutcomes; ++i) s[ToString(SolverOutcome(i))] = solver_outcomes[i];
  j["ipopt_iterations"] = {
      {"mean", solver_calls() > 0 ? double(ipopt_iterations) / solver_calls() : 0.0},
      {"max", max_ipopt_iterations}};
  j["latency_ms"] = Latency(latency_ms);
  j["solver_latency_ms"] = Latency(solver_latency_ms);
}

SafetyLayer::SafetyLayer(std::unique_ptr<core::Controller> inner, SafetyConfig config)
    : inner_(std::move(inner)), config_(std::move(config)) {
  ValidateSafetyConfig(config_);
}

void SafetyConfig::Validate() const { ValidateSafetyConfig(*this); }

std::string SafetyLayer::Information(const core::Model& model) const {
  const double range = LayerSensingRange(model);
  std::ostringstream s;
  s << inner_->Information(model) << "; layer: ";
  if (range == std::numeric_limits<double>::infinity()) {
    s << "full state";
  } else {
    s << "sensing " << range << " m";
  }
  return s.str();
}

void SafetyLayer::BeginEpisode(const core::Model& model, const core::EpisodeState& state) {
  inner_->BeginEpisode(model, state);
  last_solution_.assign(state.uavs.size(), Vec3::Zero());
  has_last_solution_.assign(state.uavs.size(), 0);
}

void SafetyLayer::EndEpisode(const core::Model& model, const core::EpisodeState& state) {
  inner_->EndEpisode(model, state);
}

void SafetyLayer::Act(const core::Model& model, const core::EpisodeState& state,
                      const core::Observation* observation, std::vector<Vec3>* actions) {
  inner_->Act(model, state, observation, actions);
  last_act_.assign(state.uavs.size(), Intervention{});
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    if (!state.uavs[i].active()) continue;
    const Vec3 nominal = (*actions)[i];
    const ProjectionOutcome out = Project(model, state, i, nominal);
    (*actions)[i] = out.action;
    // The same test as SafetyStats::modified, so the recorded marks add up to that counter.
    if (out.path != ProjectionPath::kNonFinite && out.action != nominal) {
      last_act_[i] = {true, nominal, out.path, out.fallback};
    }
  }
}

void SafetyLayer::DescribeLastStep(int uav, nlohmann::json* record) const {
  inner_->DescribeLastStep(uav, record);
  if (uav < 0 || uav >= static_cast<int>(last_act_.size()) || !last_act_[uav].changed) return;
  const Intervention& in = last_act_[uav];
  (*record)["safety"] = {{"a_nominal", {in.nominal.x(), in.nominal.y(), in.nominal.z()}},
                         {"path", ToString(in.path)},
                         {"fallback", in.fallback}};
}

ProjectionOutcome SafetyLayer::Project(const core::Model& model, const core::EpisodeState& state,
                                       int uav, const Vec3& nominal) {
  if (last_solution_.size() != state.uavs.size()) {
    last_solution_.assign(state.uavs.size(), Vec3::Zero());
    has_last_solution_.assign(state.uavs.size(), 0);
  }
  const auto t0 = Clock::now();
  ProjectionOutcome out = ProjectUncounted(model, state, uav, nominal);
  out.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  Count(out, nominal);
  return out;
}

ProjectionOutcome SafetyLayer::ProjectUncounted(const core::Model& model,
                                                const core::EpisodeState& state, int uav,
                                                const Vec3& nominal) {
  ProjectionOutcome out;
  out.action = nominal;
  if (!nominal.allFinite()) {
    out.path = ProjectionPath::kNonFinite;
    return out;
  }
  ProblemOptions options = config_.problem;
  options.sensing_range = LayerSensingRange(model);
  // No more than the wrapped controller knows: an onboard one's delayed view of the others.
  options.onboard_view = inner_->placement() == core::Placement::kOnboard;
  const NominalCheck check = BuildProblem(model, state, uav, nominal, options, &problem_);
  if (check.safe) return out;

  auto take_fallback = [&]() {
    out.fallback = true;
    out.action = config_.fallback == FallbackMode::kNominal ? nominal
                                                            : Brake(model.config(), state.uavs[uav].v);
  };
  if (check.provably_infeasible) {
    out.path = ProjectionPath::kCertifiedInfeasible;
    take_fallback();
    return out;
  }

  // Ipopt starts from the most feasible of the candidates met on the way.
  Vec3 start = ClipToLimits(problem_, nominal);
  if (config_.analytic_projection) {
    Vec3 x;
    if (CertifiedProjection(problem_, config_.analytic_collision_rows, &x, &start) &&
        ActionIsSafe(model, state, uav, x, options.sensing_range, options.onboard_view)) {
      out.path = ProjectionPath::kAnalytic;
      out.action = x;
      return out;
    }
    if (ProvablyInfeasiblePair(problem_)) {
      out.path = ProjectionPath::kCertifiedInfeasible;
      take_fallback();
      return out;
    }
  }
  if (has_last_solution_[uav] &&
      MinConstraint(problem_, last_solution_[uav]) > MinConstraint(problem_, start)) {
    start = last_solution_[uav];
  }

  out.path = ProjectionPath::kIpopt;
  const SolverResult r = SolveWithIpopt(problem_, start, config_.ipopt);
  out.has_solver_outcome = true;
  out.solver_outcome = r.outcome;
  out.iterations = r.iterations;
  // Only a converged point is used, and only after the independent re-check. A point from an
  // iteration or time limit is not (the paper: past the budget the original action applies);
  // it would also make runs depend on the machine's speed.
  const bool converged =
      r.outcome == SolverOutcome::kSolved || r.outcome == SolverOutcome::kAcceptable;
  if (converged && r.has_point) {
    if (ActionIsSafe(model, state, uav, r.action, options.sensing_range,
                     options.onboard_view)) {
      out.action = r.action;
      last_solution_[uav] = r.action;
      has_last_solution_[uav] = 1;
      return out;
    }
    out.recheck_failed = true;
  }
  take_fallback();
  return out;
}

void SafetyLayer::Count(const ProjectionOutcome& out, const Vec3& nominal) {
  SafetyStats& s = stats_;
  ++s.uav_steps;
  ++s.paths[static_cast<int>(out.path)];
  if (out.has_solver_outcome) {
    ++s.solver_outcomes[static_cast<int>(out.solver_outcome)];
    s.ipopt_iterations += out.iterations;
    s.max_ipopt_iterations = std::max(s.max_ipopt_iterations, out.iterations);
    s.solver_latency_ms.push_back(static_cast<float>(out.latency_ms));
  }
  if (out.fallback) {
    ++s.fallbacks;
    const bool declared = out.path == ProjectionPath::kCertifiedInfeasible ||
                          (out.has_solver_outcome &&
                           (out.solver_outcome == SolverOutcome::kInfeasible ||
                            out.solver_outcome == SolverOutcome::kRestorationFailed));
    s.infeasible += declared;
  }
  s.recheck_failures += out.recheck_failed;
  s.modified += out.path != ProjectionPath::kNonFinite && out.action != nominal;
  s.latency_ms.push_back(static_cast<float>(out.latency_ms));
}

void SafetyLayer::WriteStats(nlohmann::json* stats) const {
  inner_->WriteStats(stats);
  nlohmann::json j;
  j["layer"] = ToString(config_.mode);
  j["params"] = SafetyParamsJson(config_);
  stats_.WriteJson(&j);
  (*stats)["safety_stats"] = j;
}

}  // namespace vp::safety
