#include "planners/reactive.h"

#include <algorithm>
#include <cmath>

namespace vp::planners {

using core::Vec3;

Vec3 TrackVelocity(const core::ScenarioConfig& config, const TrackingGains& gains, const Vec3& v,
                   const Vec3& v_desired) {
  Vec3 vd = v_desired;
  const double s = vd.norm();
  if (s > config.v_max) vd *= config.v_max / s;
  Vec3 a = gains.velocity_gain * (vd - v);
  const double n = a.norm();
  if (n > config.a_max) a *= config.a_max / n;
  return a;
}

Vec3 ApproachVelocity(const TrackingGains& gains, const Vec3& p, const Vec3& goal, bool stop) {
  const Vec3 e = goal - p;
  const double d = e.norm();
  if (d < 1e-9) return Vec3::Zero();
  double speed = gains.cruise_speed;
  if (stop) {
    speed = std::min({speed, std::sqrt(2.0 * gains.braking_accel * d), gains.position_gain * d});
  }
  return e * (speed / d);
}

void StraightController::Act(const core::Model& model, const core::EpisodeState& state,
                             const core::Observation*, std::vector<Vec3>* actions) {
  for (std::size_t i = 0; i < state.uavs.size(); ++i) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    (*actions)[i] = TrackVelocity(model.config(), gains_, u.v,
                                  ApproachVelocity(gains_, u.p, u.mission.destination, true));
  }
}

bool PadApproachPoint(const core::Model& model, int pad, double radius, Vec3* point) {
  const auto& structure = model.structure();
  const Vec3 landing = structure.pads()[pad].landing_point;
  const Vec3 centre = structure.components()[structure.pads()[pad].component].shape.center;
  // A pad is "covered" when some other component lies above its landing point.
  bool covered = false;
  for (const auto& comp : structure.components()) {
    const Vec3 rel = comp.shape.center - landing;
    if (rel.z() > 0.0 && std::hypot(rel.x(), rel.y()) < comp.shape.radius + 0.2 &&
        comp.kind == "pad") {
      covered = true;
    }
  }
  if (!covered) return false;
  Vec3 out(centre.x(), centre.y(), 0.0);
  const double r = out.norm();
  if (r < 1e-9) return false;
  out *= radius / r;
  out.z() = landing.z();
  *point = out;
  return true;
}

void PotentialController::BeginEpisode(const core::Model& model, const core::EpisodeState& state) {
  routes_.assign(state.uavs.size(), {});
  if (!config_.lower_pad_approach) return;
  for (std::size_t i = 0; i < state.uavs.size(); ++i) {
    const core::Mission& m = state.uavs[i].mission;
    Vec3 approach;
    if (!PadApproachPoint(model, m.pad, config_.approach_radius, &approach)) continue;
    if (m.type == core::MissionType::kLanding) {
      // Descend outside the vertiport, then slide in under the upper layer.
      routes_[i] = {Vec3(approach.x(), approach.y(), m.start.z()), approach};
    } else {
      routes_[i] = {approach, Vec3(approach.x(), approach.y(), m.destination.z())};
    }
  }
}

void PotentialController::Act(const core::Model& model, const core::EpisodeState& state,
                              const core::Observation*, std::vector<Vec3>* actions) {
  const core::ScenarioConfig& c = model.config();
  const auto& components = model.structure().components();
  for (std::size_t i = 0; i < state.uavs.size(); ++i) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    std::vector<Vec3>& route = routes_[i];
    while (!route.empty() && (route.front() - u.p).norm() < config_.waypoint_tolerance) {
      route.erase(route.begin());
    }
    const bool final_leg = route.empty();
    Vec3 v_des = ApproachVelocity(config_.gains, u.p,
                                  final_leg ? u.mission.destination : route.front(), final_leg);

    auto repel = [&](const Vec3& away, double distance, double influence, double sideways) {
      if (distance >= influence) return;
      const double n = away.norm();
      if (n < 1e-9) return;
      const Vec3 dir = away / n;
      const double w = config_.repulsion_speed * (1.0 - std::max(0.0, distance) / influence);
      v_des += w * dir;
      if (sideways != 0.0) {
        // Rotate about z so two UAVs meeting head-on pass on the same side.
        v_des += sideways * w * Vec3(-dir.y(), dir.x(), 0.0);
      }
    };
    for (std::size_t j = 0; j < state.uavs.size(); ++j) {
      const core::UavState& o = state.uavs[j];
      if (j == i || !o.active()) continue;
      const Vec3 away = u.p - o.p;
      repel(away, away.norm() - 2.0 * c.uav_radius - c.delta, config_.uav_influence,
            config_.tangential_ratio);
    }
    for (const core::NceState& o : state.nces) {
      const Vec3 predicted = o.p + 1.0 * o.v;
      const Vec3 away = u.p - predicted;
      repel(away, away.norm() - c.uav_radius - c.nce_radius - c.delta, config_.nce_influence, 0.0);
    }
    for (const auto& comp : components) {
      const geometry::PointCylinderResult r = geometry::PointCylinderDistance(u.p, comp.shape);
      const double d = r.signed_distance - c.uav_radius - c.delta;
      if (d >= config_.structure_influence) continue;
      Vec3 away = u.p - r.nearest_point;
      if (r.signed_distance < 0.0) away = -away;
      repel(away, d, config_.structure_influence, 0.0);
    }
    (*actions)[i] = TrackVelocity(c, config_.gains, u.v, v_des);
  }
}

}  // namespace vp::planners
