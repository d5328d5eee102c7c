#include "planners/ompl_controller.h"

#include "core/world_view.h"

#include "core/metrics.h"
#include "base/rng.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace vp::planners {
namespace {

using core::Vec3;

constexpr std::size_t kMaxFailureExamples = 8;
// A UAV without a plan is predicted within its braking distance; if it follows the potential
// field instead, its prediction also grows like an NCE's, at this rate and up to this radius.
constexpr double kFallbackInflationRate = 0.2;  // m/s
constexpr double kFallbackInflationMax = 1.0;   // m

nlohmann::json Percentiles(const std::vector<double>& values) {
  const core::DistributionStats d = core::Describe(values);
  nlohmann::json j;
  j["count"] = d.count;
  j["mean"] = d.mean;
  j["p50"] = d.median;
  j["p95"] = d.p95;
  j["max"] = d.max;
  return j;
}

}  // namespace

OmplController::OmplController(const core::Model& model, std::string name, const OmplConfig& config)
    : model_(&model), name_(std::move(name)), config_(config), planner_(model, config) {}

void OmplController::BeginEpisode(const core::Model& model, const core::EpisodeState& state) {
  const int n = static_cast<int>(state.uavs.size());
  tracks_.assign(n, UavTrack{});
  episode_replans_ = 0;
  episode_fallbacks_ = 0;
  if (config_.fallback == OmplFallback::kPotential) potential_.BeginEpisode(model, state);

  // NCE velocities are unknown before they have moved: predict them in place, growing at the
  // scenario's NCE speed, until the first observed velocity replaces the prediction.
  const core::ScenarioConfig& c = model.config();
  nce_predictions_.clear();
  core::WorldView world(model);
  world.Update(state);
  for (const core::Entity& nce : world.nces()) {
    MovingSphere s;
    s.p0 = nce.p;
    s.v0 = nce.v;
    s.origin_step = state.t;
    s.threshold = nce.threshold;
    s.margin = config_.nce_margin;
    s.inflation_rate = nce.v.isZero() ? std::max(config_.nce_inflation_rate, c.nce_speed) : config_.nce_inflation_rate;
    s.inflation_max = config_.nce_inflation_max;
    nce_predictions_.push_back(s);
  }

  order_.clear();
  for (int pass = 0; pass < 2; ++pass) {
    const core::MissionType type = pass == 0 ? core::MissionType::kTakeoff : core::MissionType::kLanding;
    for (int i = 0; i < n; ++i) {
      if (state.uavs[i].mission.type == type) order_.push_back(i);
    }
  }
  for (int i : order_) {
    if (state.uavs[i].active() && !PlanUav(i, state, /*initial=*/true, "initial")) {
      ++stats_.fallback_events;
      ++episode_fallbacks_;
    }
  }
}

bool OmplController::UpdatePredictions(const core::EpisodeState& state) {
  const double dt = model_->config().dt;
  bool changed = false;
  for (std::size_t k = 0; k < state.nces.size(); ++k) {
    MovingSphere& s = nce_predictions_[k];
    const core::NceState& nce = state.nces[k];
    const bool violated = (nce.p - s.PositionAt(state.t, dt)).norm() > config_.nce_violation_tolerance;
    const bool first_velocity = s.v0.isZero() && !nce.v.isZero();
    if (!violated && !first_velocity) continue;
    s.p0 = nce.p;
    s.v0 = nce.v;
    s.origin_step = state.t;
    s.inflation_rate = config_.nce_inflation_rate;
    ++stats_.nce_repredictions;
    changed = true;
  }
  return changed;
}

DynamicObstacles OmplController::ObstaclesFor(int uav, const core::EpisodeState& state) const {
  const core::ScenarioConfig& c = model_->config();
  DynamicObstacles o;
  thread_local core::WorldView world;
  world.Reset(*model_);
  world.Update(state);
  for (const core::Entity& other : world.uavs()) {
    const int j = other.index;
    if (j == uav) continue;
    if (!tracks_[j].plan.empty()) {
      o.uav_plans.push_back(&tracks_[j].plan);
      continue;
    }
    // No plan: it brakes to a stop along its velocity; a sphere covers that segment.
    const Vec3 stop = other.v * (other.v.norm() / (2.0 * c.a_max));
    MovingSphere s;
    s.p0 = other.p + 0.5 * stop;
    s.origin_step = state.t;
    s.threshold = other.threshold + 0.5 * stop.norm();
    s.margin = config_.uav_margin;
    if (config_.fallback == OmplFallback::kPotential) {
      s.inflation_rate = kFallbackInflationRate;
      s.inflation_max = kFallbackInflationMax;
    }
    o.spheres.push_back(s);
  }
  o.spheres.insert(o.spheres.end(), nce_predictions_.begin(), nce_predictions_.end());
  return o;
}

bool OmplController::PlanUav(int uav, const core::EpisodeState& state, bool initial, const std::string& reason) {
  const core::ScenarioConfig& c = model_->config();
  const core::UavState& u = state.uavs[uav];
  UavTrack& track = tracks_[uav];
  PlanRequest r;
  r.p = u.p;
  r.v = u.v;
  r.start_step = state.t;
  r.max_steps = std::min(static_cast<int>(std::lround(config_.plan_horizon_s / c.dt)), c.horizon_steps - state.t);
  r.mission = u.mission;
  r.obstacles = ObstaclesFor(uav, state);
  // Per episode, UAV and attempt: the same episode is planned the same way by any process.
  r.seed = core::DeriveSeed(state.seed, static_cast<std::uint64_t>(state.episode),
                            (static_cast<std::uint64_t>(uav) << 32) | static_cast<std::uint64_t>(track.attempts));
  r.time_budget_s = initial ? config_.initial_time_budget_s : config_.time_budget_s;
  r.max_iterations = config_.max_iterations;
  ++track.attempts;
  track.last_attempt_step = state.t;

  PlanResult result;
  try {
    result = planner_.Plan(r);
  } catch (const std::exception& e) {
    // Plan() turns planner trouble into statuses; anything else (allocation, ...) lands here.
    result.status = PlanStatus::kError;
    result.message = std::string("exception: ") + e.what();
    ++stats_.failures["exception"];
  }

  (initial ? stats_.initial_times_s : stats_.replan_times_s).push_back(result.time_s);
  if (!initial) {
    ++stats_.replan_reasons[reason];
    ++episode_replans_;
  }
  track.last_attempt_failed = !result.solved();
  if (result.solved()) {
    ++(initial ? stats_.initial_solved : stats_.replans_solved);
    track.plan = std::move(result.trajectory);
    return true;
  }
  ++stats_.failures[ToString(result.status)];
  if (stats_.failure_examples.size() < kMaxFailureExamples) {
    stats_.failure_examples.push_back("episode " + std::to_string(state.episode) + " uav " +
                                      std::to_string(uav) + " step " + std::to_string(state.t) + " (" +
                                      reason + "): " + ToString(result.status) + ": " + result.message);
  }
  return false;
}

void OmplController::DropPlan(int uav) {
  if (tracks_[uav].plan.empty()) return;
  tracks_[uav].plan = Trajectory{};
  ++stats_.fallback_events;
  ++episode_fallbacks_;
}

void OmplController::Act(const core::Model& model, const core::EpisodeState& state, const core::Observation*,
                         std::vector<Vec3>* actions) {
  const core::ScenarioConfig& c = model.config();
  const int t = state.t;
  // New predictions may free what blocked a UAV without a plan: it need not wait to retry.
  const bool predictions_changed = UpdatePredictions(state);

  const int keep_steps = static_cast<int>(std::lround(config_.keep_plan_s / c.dt));
  for (int i : order_) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    UavTrack& track = tracks_[i];
    const bool may_retry = !track.last_attempt_failed || t - track.last_attempt_step >= config_.retry_interval_steps;
    if (track.plan.empty()) {
      if (may_retry || predictions_changed) PlanUav(i, state, false, "retry");
      continue;
    }
    if (t >= track.plan.end_step()) {
      // The plan is over but the mission is not: something external moved the UAV.
      if (!PlanUav(i, state, false, "plan_end")) DropPlan(i);
      continue;
    }
    if ((u.p - track.plan.p[track.plan.Index(t)]).norm() > config_.deviation_tolerance) {
      if (!PlanUav(i, state, false, "deviation")) DropPlan(i);
      continue;
    }
    const int conflict = planner_.checker().FirstConflict(track.plan, t, ObstaclesFor(i, state),
                                                          config_.recheck_margin_scale);
    if (conflict < 0) continue;
    const bool replanned = may_retry && PlanUav(i, state, false, "conflict");
    if (!replanned) {
      if (conflict - t <= keep_steps) {
        DropPlan(i);
      } else {
        ++stats_.kept_plan_steps;
      }
    }
  }

  if (config_.fallback == OmplFallback::kPotential) {
    potential_actions_.assign(state.uavs.size(), Vec3::Zero());
    potential_.Act(model, state, nullptr, &potential_actions_);
  }
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    const Trajectory& plan = tracks_[i].plan;
    if (!plan.empty() && t < plan.end_step()) {
      const int k = plan.Index(t);
      (*actions)[i] = plan.a[k] + config_.position_gain * (plan.p[k] - u.p) +
                      config_.velocity_gain * (plan.v[k] - u.v);
      continue;
    }
    ++stats_.fallback_steps;
    if (config_.fallback == OmplFallback::kPotential) {
      (*actions)[i] = potential_actions_[i];
    } else {
      // Stop as fast as the limits allow; the simulator clips to a_max.
      (*actions)[i] = -u.v / c.dt;
    }
  }
}

void OmplController::EndEpisode(const core::Model&, const core::EpisodeState&) {
  stats_.replans_per_episode.push_back(episode_replans_);
  stats_.fallbacks_per_episode.push_back(episode_fallbacks_);
}

void OmplController::WriteStats(nlohmann::json* out) const {
  nlohmann::json& j = *out;
  j["planner"] = config_.planner;
  j["time_budget_s"] = config_.time_budget_s;
  j["initial_time_budget_s"] = config_.initial_time_budget_s;
  j["max_iterations"] = config_.max_iterations;
  const nlohmann::json params = OmplParamsJson(config_);  // every setting used, from the one table
  j["fallback_mode"] = params["fallback"];  // the name the table declares
  j["ompl_params"] = params;
  j["initial_plans"] = {{"count", stats_.initial_times_s.size()},
                        {"solved", stats_.initial_solved},
                        {"time_s", Percentiles(stats_.initial_times_s)}};
  j["replans"] = {{"count", stats_.replan_times_s.size()},
                  {"solved", stats_.replans_solved},
                  {"time_s", Percentiles(stats_.replan_times_s)},
                  {"reasons", stats_.replan_reasons}};
  j["replan_time_s"] = Percentiles(stats_.replan_times_s);
  std::vector<double> per_episode(stats_.replans_per_episode.begin(), stats_.replans_per_episode.end());
  j["replans_per_episode"] = Percentiles(per_episode);
  j["failures"] = stats_.failures;
  j["failure_examples"] = stats_.failure_examples;
  std::int64_t episodes_with_fallback = 0;
  for (int f : stats_.fallbacks_per_episode) episodes_with_fallback += f > 0;
  j["fallbacks"] = {{"events", stats_.fallback_events},
                    {"uav_steps", stats_.fallback_steps},
                    {"episodes_with_fallback", episodes_with_fallback}};
  j["kept_plan_steps"] = stats_.kept_plan_steps;
  j["nce_repredictions"] = stats_.nce_repredictions;
}

}  // namespace vp::planners
