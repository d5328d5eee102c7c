#include "planners/reactive.h"

#include "core/world_view.h"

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
  const Vec3 centre =
      geometry::FeaturesOf(structure.components()[structure.pads()[pad].component].shape).center;
  // A pad is "covered" when some other component lies above its landing point.
  bool covered = false;
  for (const auto& comp : structure.components()) {
    const geometry::ShapeFeatures s = geometry::FeaturesOf(comp.shape);
    const Vec3 rel = s.center - landing;
    if (rel.z() > 0.0 && std::hypot(rel.x(), rel.y()) < s.radius + 0.2 &&
        comp.kind == geometry::ComponentKind::kPad) {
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

Vec3 PotentialController::CurrentTarget(const core::Model& model, const core::UavState& uav,
                                       bool* is_destination) const {
  const core::Mission& m = uav.mission;
  *is_destination = true;
  Vec3 column;
  if (!config_.lower_pad_approach ||
      !PadApproachPoint(model, m.pad, config_.approach_radius, &column)) {
    return m.destination;
  }
  const Vec3& p = uav.p;
  const double to_column = std::hypot(p.x() - column.x(), p.y() - column.y());
  const bool in_column = to_column < config_.column_capture;
  const bool in_corridor = std::hypot(p.x(), p.y()) < config_.approach_radius - config_.column_capture &&
                           p.z() < config_.corridor_height;
  const bool at_column_foot = (p - column).norm() < config_.waypoint_tolerance;
  *is_destination = false;
  if (m.type == core::MissionType::kLanding) {
    if (in_corridor || at_column_foot) {
      *is_destination = true;
      return m.destination;
    }
    if (in_column) return column;  // descend to the corridor height
    // Head for the top of the column at the current height (never below the corridor).
    return Vec3(column.x(), column.y(), std::max(p.z(), config_.corridor_height + 0.3));
  }
  if (in_corridor) return column;  // slide out under the upper layer
  const Vec3 column_top(column.x(), column.y(), m.destination.z());
  if (in_column && (p - column_top).norm() > config_.waypoint_tolerance) return column_top;
  *is_destination = true;
  return m.destination;
}

void PotentialController::Act(const core::Model& model, const core::EpisodeState& state,
                              const core::Observation*, std::vector<Vec3>* actions) {
  const core::ScenarioConfig& c = model.config();
  thread_local core::WorldView world;
  world.Reset(model);
  // Onboard with a real link every UAV has its own view of the others; otherwise one for all.
  const bool per_uav = placement_ == core::Placement::kOnboard && state.link.enabled();
  if (!per_uav) world.Update(state);
  for (std::size_t i = 0; i < state.uavs.size(); ++i) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    if (per_uav) world.UpdateAsSeenBy(state, static_cast<int>(i));
    bool final_leg = true;
    const Vec3 target = CurrentTarget(model, u, &final_leg);
    Vec3 v_des = ApproachVelocity(config_.gains, u.p, target, final_leg);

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
    for (const core::Entity& o : world.uavs()) {
      if (o.index == static_cast<int>(i)) continue;
      const Vec3 away = u.p - o.p;
      repel(away, core::WorldView::SurfaceGap(o, away.norm()) - c.delta, config_.uav_influence,
            config_.tangential_ratio);
    }
    for (const core::Entity& o : world.nces()) {
      const Vec3 predicted = o.p + 1.0 * o.v;
      const Vec3 away = u.p - predicted;
      repel(away, core::WorldView::SurfaceGap(o, away.norm()) - c.delta, config_.nce_influence, 0.0);
    }
    for (const core::Entity& o : world.structure()) {
      const geometry::SurfacePoint r = geometry::NearestSurfacePoint(u.p, *o.shape);
      const double d = core::WorldView::SurfaceGap(o, r.signed_distance) - c.delta;
      if (d >= config_.structure_influence) continue;
      Vec3 away = u.p - r.nearest_point;
      if (r.signed_distance < 0.0) away = -away;
      repel(away, d, config_.structure_influence, 0.0);
    }
    (*actions)[i] = TrackVelocity(c, config_.gains, u.v, v_des);
  }
}

}  // namespace vp::planners
