#include "planners/ompl_world.h"

#include "planners/reactive.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace vp::planners {
namespace {

// Route guide shape: lookahead of the pure pursuit, speed at corners, braking deceleration
// assumed by the speed profile (below a_max so the profile is always flyable), gains.
constexpr double kLookahead = 0.3;         // m
constexpr double kCornerSpeed = 0.3;       // m/s
constexpr double kBrakingAccel = 0.6;      // m/s^2
constexpr double kStopGain = 1.0;          // 1/s: speed = gain * distance near the end
constexpr double kVelocityGain = 3.0;      // 1/s
constexpr double kCornerCosine = 0.97;     // turns sharper than ~14 degrees are corners
// Free voxels must be strictly farther than the largest margin the checker applies.
constexpr double kOccupancySlack = 0.01;   // m

}  // namespace

int Trajectory::Index(int step) const {
  const int k = step - start_step;
  return std::clamp(k, 0, static_cast<int>(p.size()) - 1);
}

double MovingSphere::InflationAt(int step, double dt) const {
  const double tau = std::max(0, step - origin_step) * dt;
  return std::min(inflation_rate * tau, inflation_max);
}

geometry::OccupancyOptions CheckerOccupancyOptions(const core::Model& model, const Margins& margins) {
  geometry::OccupancyOptions o;
  o.resolution = 0.05;
  o.inflate = model.structure_threshold() + margins.structure + kOccupancySlack;
  return o;
}

SpaceTimeChecker::SpaceTimeChecker(const core::Model& model,
                                   const geometry::StructureOccupancy& occupancy,
                                   const Margins& margins)
    : model_(&model), occupancy_(&occupancy), margins_(margins), world_(model) {
  // The pre-check is only sound if a free voxel is beyond the largest margin ever applied.
  assert(occupancy.options().inflate >= model.structure_threshold() + margins.structure);
}

double SpaceTimeChecker::RampFactor(int step, int ramp_origin) const {
  if (margins_.ramp_steps <= 0) return 1.0;
  return std::clamp(double(step - ramp_origin) / margins_.ramp_steps, 0.0, 1.0);
}

int SpaceTimeChecker::RampOrigin(const Vec3& p, int step, const DynamicObstacles& obstacles) const {
  const int full = step - margins_.ramp_steps;
  return IsValid(p, step, obstacles, full) ? full : step;
}

bool SpaceTimeChecker::InAirspace(const Vec3& p) const {
  return model_->config().InAirspace(p);
}

bool SpaceTimeChecker::StructureValid(const Vec3& p, double margin) const {
  if (!occupancy_->IsOccupied(p)) return true;
  double sd = 0.0;
  const core::Entity* nearest = world_.NearestStructure(p, &sd);
  return sd > (nearest ? nearest->threshold : model_->structure_threshold()) + margin;
}

bool SpaceTimeChecker::IsValid(const Vec3& p, int step, const DynamicObstacles& obstacles,
                               int ramp_origin, double scale) const {
  if (!InAirspace(p)) return false;
  const double f = scale * RampFactor(step, ramp_origin);
  if (!StructureValid(p, f * margins_.structure)) return false;
  const double dt = model_->config().dt;
  const double uav_threshold = model_->uav_uav_threshold();
  for (const Trajectory* plan : obstacles.uav_plans) {
    if (plan->empty() || (step > plan->end_step() && plan->reaches_goal)) continue;
    // Of two plans, the later-ramped one was checked with its own ramp: re-checks use the same.
    const double fp = scale * RampFactor(step, std::max(ramp_origin, plan->ramp_origin));
    const double r = uav_threshold + fp * margins_.uav;
    if ((p - plan->p[plan->Index(step)]).squaredNorm() <= r * r) return false;
  }
  for (const MovingSphere& s : obstacles.spheres) {
    const double r = s.threshold + f * s.margin + s.InflationAt(step, dt);
    if ((p - s.PositionAt(step, dt)).squaredNorm() <= r * r) return false;
  }
  return true;
}

int SpaceTimeChecker::FirstConflict(const Trajectory& plan, int from_step,
                                    const DynamicObstacles& obstacles, double scale) const {
  for (int s = std::max(from_step + 1, plan.start_step); s <= plan.end_step(); ++s) {
    if (!IsValid(plan.p[plan.Index(s)], s, obstacles, plan.ramp_origin, scale)) return s;
  }
  return -1;
}

double SpaceTimeChecker::Clearance(const Vec3& p, int step, const DynamicObstacles& obstacles) const {
  const core::ScenarioConfig& c = model_->config();
  double sd = 0.0;
  const core::Entity* nearest = world_.NearestStructure(p, &sd);
  double gap = nearest ? core::WorldView::SurfaceGap(*nearest, sd) : sd - c.uav_radius;
  for (const Trajectory* plan : obstacles.uav_plans) {
    if (plan->empty() || (step > plan->end_step() && plan->reaches_goal)) continue;
    gap = std::min(gap, (p - plan->p[plan->Index(step)]).norm() - 2.0 * c.uav_radius);
  }
  for (const MovingSphere& s : obstacles.spheres) {
    // threshold = r_uav + r_obstacle + delta, so the surface gap is d - (threshold - delta).
    gap = std::min(gap, (p - s.PositionAt(step, c.dt)).norm() - (s.threshold - c.delta));
  }
  return gap;
}

double SafeAltitude(const core::Model& model, double margin) {
  Vec3 lo, hi;
  model.structure().Bounds(&lo, &hi);
  return hi.z() + model.structure_threshold() + margin;
}

std::vector<Vec3> MissionRoute(const core::Model& model, const core::Mission& mission,
                               double approach_radius, double safe_altitude) {
  std::vector<Vec3> route;
  Vec3 approach;
  if (mission.pad >= 0 && PadApproachPoint(model, mission.pad, approach_radius, &approach)) {
    const Vec3 above(approach.x(), approach.y(), safe_altitude);
    if (mission.type == core::MissionType::kLanding) {
      route = {mission.start, above, approach, mission.destination};
    } else {
      route = {mission.start, approach, above, mission.destination};
    }
  } else {
    route = {mission.start, mission.destination};
  }
  route.erase(std::unique(route.begin(), route.end(),
                          [](const Vec3& a, const Vec3& b) { return (a - b).norm() < 1e-9; }),
              route.end());
  return route;
}

RouteGuide::RouteGuide(std::vector<Vec3> route, const core::ScenarioConfig& config,
                       double cruise_speed)
    : route_(std::move(route)),
      cruise_speed_(std::min(cruise_speed, config.v_max)),
      a_max_(config.a_max),
      v_max_(config.v_max) {
  assert(!route_.empty());
  cumulative_.assign(route_.size(), 0.0);
  corner_.assign(route_.size(), false);
  for (std::size_t i = 1; i < route_.size(); ++i) {
    cumulative_[i] = cumulative_[i - 1] + (route_[i] - route_[i - 1]).norm();
  }
  for (std::size_t i = 1; i + 1 < route_.size(); ++i) {
    const Vec3 in = (route_[i] - route_[i - 1]).normalized();
    const Vec3 out = (route_[i + 1] - route_[i]).normalized();
    corner_[i] = in.dot(out) < kCornerCosine;
  }
}

double RouteGuide::Project(const Vec3& p) const {
  if (route_.size() == 1) return 0.0;
  double best_d = 1e300, best_s = 0.0;
  for (std::size_t i = 0; i + 1 < route_.size(); ++i) {
    const Vec3 ab = route_[i + 1] - route_[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - route_[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d = (p - (route_[i] + t * ab)).squaredNorm();
    // Ties go to the later segment: at a corner, progress is what counts.
    if (d <= best_d) {
      best_d = d;
      best_s = cumulative_[i] + t * std::sqrt(len2);
    }
  }
  return best_s;
}

Vec3 RouteGuide::PointAt(double s) const {
  if (s <= 0.0 || route_.size() == 1) return route_.front();
  for (std::size_t i = 0; i + 1 < route_.size(); ++i) {
    if (s <= cumulative_[i + 1]) {
      const double len = cumulative_[i + 1] - cumulative_[i];
      const double t = len > 0.0 ? (s - cumulative_[i]) / len : 0.0;
      return route_[i] + t * (route_[i + 1] - route_[i]);
    }
  }
  return route_.back();
}

Vec3 RouteGuide::DirectionAt(double s) const {
  if (route_.size() == 1) return Vec3::Zero();
  std::size_t i = 0;
  while (i + 2 < route_.size() && s > cumulative_[i + 1]) ++i;
  return (route_[i + 1] - route_[i]).normalized();
}

double RouteGuide::SpeedAt(double s) const {
  double speed = cruise_speed_;
  for (std::size_t i = 1; i + 1 < route_.size(); ++i) {
    if (corner_[i] && cumulative_[i] >= s) {
      speed = std::min(speed, std::sqrt(kCornerSpeed * kCornerSpeed +
                                        2.0 * kBrakingAccel * (cumulative_[i] - s)));
      break;  // the next corner bounds the speed; later ones are farther
    }
  }
  return std::min(speed, std::sqrt(2.0 * kBrakingAccel * std::max(0.0, length() - s)));
}

Vec3 RouteGuide::Acceleration(const Vec3& p, const Vec3& v) const {
  const double s = Project(p);
  const double s_target = std::min(s + kLookahead, length());
  const Vec3 target = PointAt(s_target);
  double speed = SpeedAt(s);
  const Vec3 to_end = route_.back() - p;
  if (s_target >= length()) {
    // Final approach: aim at the destination itself and stop there.
    const double d = to_end.norm();
    speed = std::min({speed, kStopGain * d, std::sqrt(2.0 * kBrakingAccel * d)});
  }
  const Vec3 dir = target - p;
  const double n = dir.norm();
  const Vec3 v_des = n > 1e-9 ? Vec3(dir * (std::min(speed, v_max_) / n)) : Vec3::Zero();
  Vec3 a = kVelocityGain * (v_des - v);
  const double an = a.norm();
  if (an > a_max_) a *= a_max_ / an;
  return a;
}

}  // namespace vp::planners
