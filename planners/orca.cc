#include "planners/orca.h"

#include "base/param_table.h"
#include "core/world_view.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

namespace vp::planners {

using core::Vec3;

// --- Parameters ---------------------------------------------------------------------------------

namespace {

using io::ConfigError;
using io::kNoBound;
using nlohmann::json;
using K = io::ParamKind;
using Param = io::Param<OrcaConfig>;

Param Positive(const char* name, const char* unit, double OrcaConfig::*m, const char* doc) {
  return io::Field(name, K::kReal, unit, 0.0, true, kNoBound, true, m, doc, "must be a finite number > 0");
}

// The one list of OrcaConfig's settable fields: the `orca,key=value` options, Validate(), the
// help text and the summary.json echo.
const std::vector<Param>& Params() {
  static const std::vector<Param> params = [] {
    Param range;
    range.name = "neighbor_dist";
    range.kind = K::kReal;
    range.unit = "m";
    range.lo = 0.0;
    range.lo_open = true;
    range.hi_open = true;
    range.rule = "must be a finite number > 0 or 'scenario'";
    range.doc = "surface distance within which UAVs, NCEs and structure components are avoided; "
                "'scenario': the scenario's sensing_range";
    range.choices = {"scenario"};
    range.get = [](const OrcaConfig& c) {
      return c.neighbor_dist ? json(*c.neighbor_dist) : json("scenario");
    };
    range.set = [](OrcaConfig* c, const json& v) {
      if (v == "scenario") {
        c->neighbor_dist.reset();
      } else {
        c->neighbor_dist = v.get<double>();
      }
    };
    return std::vector<Param>{
        range,
        io::Field("max_neighbors", K::kInt, "", 0, false, 1000, false, &OrcaConfig::max_neighbors,
                  "nearest UAVs and NCEs given a half-space (structure components: all in range)"),
        Positive("time_horizon", "s", &OrcaConfig::time_horizon,
                 "ORCA horizon against other UAVs (each takes half the responsibility)"),
        Positive("time_horizon_obstacles", "s", &OrcaConfig::time_horizon_obstacles,
                 "horizon against structure components and NCEs (full responsibility)"),
        io::Field("margin", K::kReal, "m", 0.0, false, kNoBound, true, &OrcaConfig::margin,
                  "added to every collision threshold (r_uav + r + delta)", "must be a finite number >= 0"),
        io::Field("speed_fraction", K::kReal, "1", 0.0, true, 1.0, false, &OrcaConfig::speed_fraction,
                  "preferred cruise speed as a share of v_max"),
        Positive("braking_accel", "m/s^2", &OrcaConfig::braking_accel,
                 "deceleration of the stopping profile at the destination"),
        Positive("position_gain", "1/s", &OrcaConfig::position_gain,
                 "preferred speed = gain * distance close to the destination"),
        io::Field("sidestep_speed", K::kReal, "m/s", 0.0, false, kNoBound, true, &OrcaConfig::sidestep_speed,
                  "added to the preferred velocity towards the passing side of each UAV or NCE on a "
                  "collision course (breaks symmetric deadlocks); 0: pure ORCA",
                  "must be a finite number >= 0"),
        io::Field("airspace_walls", K::kBool, "", 0, false, 0, false, &OrcaConfig::airspace_walls,
                  "treat the faces of the airspace box within range as static obstacles (at the margin)"),
        io::Field("lower_pad_approach", K::kBool, "", 0, false, 0, false, &OrcaConfig::lower_pad_approach,
                  "route missions of covered (lower) pads through a side column, as potential does"),
        Positive("approach_radius", "m", &OrcaConfig::approach_radius,
                 "distance of that column from the spine axis"),
    };
  }();
  return params;
}

}  // namespace

void OrcaConfig::Validate() const { io::CheckParams(Params(), *this); }

void SetOrcaConfigField(const std::string& key, const std::string& value, OrcaConfig* config) {
  const Param* p = io::FindParam(Params(), key);
  if (p == nullptr) {
    throw ConfigError(key + ": unknown orca option (known: " + io::JoinText(io::ParamNames(Params()), ", ") + ")");
  }
  const json v = io::ParamFromText(*p, key, value);
  if (!io::Admissible(*p, v)) io::FailValue(p->name, io::JsonValueText(v), io::RuleText(*p));
  p->set(config, v);
}

OrcaConfig ParseOrcaControllerName(const std::string& name) {
  const std::string where = "--controller: " + name.substr(0, std::min<std::size_t>(name.find(','), name.size())) + ": ";
  if (name.rfind("orca", 0) != 0 || (name.size() > 4 && name[4] != ',')) {
    throw ConfigError("--controller: '" + name + "' is not an orca controller (expected orca[,key=value...])");
  }
  OrcaConfig config;
  std::stringstream parts(name.size() > 5 ? name.substr(5) : std::string());
  std::string part;
  std::set<std::string> given;
  try {
    while (std::getline(parts, part, ',')) {
      const auto eq = part.find('=');
      if (eq == std::string::npos) throw ConfigError("option '" + part + "' is not key=value");
      const std::string key = part.substr(0, eq);
      if (!given.insert(key).second) throw ConfigError(key + ": option given twice");
      SetOrcaConfigField(key, part.substr(eq + 1), &config);
    }
    if (name.size() > 4 && name.back() == ',') throw ConfigError("empty option after ','");
    config.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError(where + e.what());
  }
  return config;
}

nlohmann::json OrcaParamsJson(const OrcaConfig& config) { return io::ParamsJson(Params(), config); }

std::string OrcaParamsHelp() { return "orca[,key=value...] keys:\n" + io::ParamsHelp(Params(), OrcaConfig()); }

std::string OrcaParamsMarkdown() { return io::ParamsMarkdown(Params(), {{"default", OrcaConfig()}}); }

// --- The 3-D linear program ---------------------------------------------------------------------
//
// Seidel-style incremental solution as in the paper's section 5.2 (and RVO2-3D): the optimum of
// the planes so far is kept; a plane it violates puts the new optimum on that plane (a 2-D
// program there), a plane that the 2-D optimum violates puts it on their intersection line (a
// 1-D program). All in the ball |v| <= r.

namespace orca {
namespace {

// Squared sines below this count as parallel (double precision; RVO2-3D uses 1e-5 in float).
constexpr double kParallel = 1e-12;

struct Line {
  Vec3 point = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();  // unit
};

// On `line`, within the ball and planes[0, plane_no): the point nearest `target`, or with
// `directional`, the one farthest along `target` (a unit direction). False if empty.
bool Program1(const std::vector<Plane>& planes, std::size_t plane_no, const Line& line, double radius,
              const Vec3& target, bool directional, Vec3* result) {
  const double dot = line.point.dot(line.direction);
  const double discriminant = dot * dot + radius * radius - line.point.squaredNorm();
  if (discriminant < 0.0) return false;  // the line misses the ball
  const double root = std::sqrt(discriminant);
  double t_lo = -dot - root, t_hi = -dot + root;
  for (std::size_t i = 0; i < plane_no; ++i) {
    // normal . (line.point + t d - point) >= 0  <=>  t (normal . d) >= normal . (point - line.point)
    const double numerator = planes[i].normal.dot(planes[i].point - line.point);
    const double denominator = planes[i].normal.dot(line.direction);
    if (denominator * denominator <= kParallel) {
      if (numerator > 0.0) return false;  // parallel and outside plane i
      continue;
    }
    const double t = numerator / denominator;
    if (denominator > 0.0) {
      t_lo = std::max(t_lo, t);
    } else {
      t_hi = std::min(t_hi, t);
    }
    if (t_lo > t_hi) return false;
  }
  double t;
  if (directional) {
    t = target.dot(line.direction) > 0.0 ? t_hi : t_lo;
  } else {
    t = std::clamp(line.direction.dot(target - line.point), t_lo, t_hi);
  }
  *result = line.point + t * line.direction;
  return true;
}

// On planes[plane_no], within the ball and planes[0, plane_no). False if empty.
bool Program2(const std::vector<Plane>& planes, std::size_t plane_no, double radius, const Vec3& target,
              bool directional, Vec3* result) {
  const Plane& plane = planes[plane_no];
  const double offset = plane.point.dot(plane.normal);  // signed distance of the plane from 0
  const double disc_sq = radius * radius - offset * offset;
  if (disc_sq < 0.0) return false;  // the ball misses the plane
  const Vec3 centre = offset * plane.normal;  // of the disc where plane and ball meet
  if (directional) {
    const Vec3 along = target - target.dot(plane.normal) * plane.normal;
    const double n = along.squaredNorm();
    *result = n <= kParallel ? centre : Vec3(centre + std::sqrt(disc_sq / n) * along);
  } else {
    *result = target + plane.normal.dot(plane.point - target) * plane.normal;  // projection
    if (result->squaredNorm() > radius * radius) {
      const Vec3 r = *result - centre;
      *result = centre + std::sqrt(disc_sq / r.squaredNorm()) * r;
    }
  }
  for (std::size_t i = 0; i < plane_no; ++i) {
    if (Violation(planes[i], *result) <= 0.0) continue;
    // The optimum moves onto the line where planes i and plane_no meet.
    const Vec3 cross = planes[i].normal.cross(plane.normal);
    if (cross.squaredNorm() <= kParallel) return false;  // parallel: plane i excludes plane_no
    Line line;
    line.direction = cross.normalized();
    // From plane.point along plane_no's plane, perpendicular to the line, onto plane i.
    const Vec3 in_plane = line.direction.cross(plane.normal);
    line.point = plane.point + (planes[i].normal.dot(planes[i].point - plane.point) /
                                in_plane.dot(planes[i].normal)) * in_plane;
    if (!Program1(planes, i, line, radius, target, directional, result)) return false;
  }
  return true;
}

// Within the ball and every plane; returns the index of the first plane that made the program
// infeasible (result: the optimum of the planes before it), or planes.size().
std::size_t Program3(const std::vector<Plane>& planes, double radius, const Vec3& target, bool directional,
                     Vec3* result) {
  if (directional) {
    *result = target * radius;
  } else if (target.squaredNorm() > radius * radius) {
    *result = target.normalized() * radius;
  } else {
    *result = target;
  }
  for (std::size_t i = 0; i < planes.size(); ++i) {
    if (Violation(planes[i], *result) <= 0.0) continue;
    const Vec3 kept = *result;
    if (!Program2(planes, i, radius, target, directional, result)) {
      *result = kept;
      return i;
    }
  }
  return planes.size();
}

// Infeasible from plane `begin` on: the point of the ball that minimises the largest violation of
// planes[num_hard..] while satisfying planes[0, num_hard) (one dimension more, solved as in the
// paper: for each plane i violated by more than the best so far, maximise along its normal with
// planes[0, num_hard) kept and, for every soft j < i, "j violated no more than i").
void Program4(const std::vector<Plane>& planes, std::size_t num_hard, std::size_t begin, double radius,
              Vec3* result) {
  double worst = 0.0;
  std::vector<Plane> projected;
  for (std::size_t i = begin; i < planes.size(); ++i) {
    if (Violation(planes[i], *result) <= worst) continue;
    projected.assign(planes.begin(), planes.begin() + num_hard);
    for (std::size_t j = num_hard; j < i; ++j) {
      Plane p;
      const Vec3 cross = planes[j].normal.cross(planes[i].normal);
      if (cross.squaredNorm() <= kParallel) {
        if (planes[i].normal.dot(planes[j].normal) > 0.0) continue;  // same direction: i decides
        p.point = 0.5 * (planes[i].point + planes[j].point);         // opposite: halfway
      } else {
        // A point of the line where planes i and j meet (equal violations there: zero).
        const Vec3 in_plane = cross.cross(planes[i].normal);
        p.point = planes[i].point + (planes[j].normal.dot(planes[j].point - planes[i].point) /
                                     in_plane.dot(planes[j].normal)) * in_plane;
      }
      p.normal = (planes[j].normal - planes[i].normal).normalized();
      projected.push_back(p);
    }
    const Vec3 kept = *result;
    if (Program3(projected, radius, planes[i].normal, true, result) < projected.size()) {
      // Feasible by construction (the previous result satisfies every projected plane); a
      // failure is rounding: keep the previous result.
      *result = kept;
    }
    worst = Violation(planes[i], *result);
  }
}

}  // namespace

Vec3 SolveLinearProgram(const std::vector<Plane>& planes, std::size_t num_hard, double max_speed,
                        const Vec3& preferred, bool* feasible) {
  Vec3 v;
  const std::size_t fail = Program3(planes, max_speed, preferred, false, &v);
  if (feasible) *feasible = fail == planes.size();
  if (fail == planes.size()) return v;
  if (fail < num_hard) {
    // The hard planes conflict among themselves: relax all of them. The result of the planes
    // before `fail` is still optimal for them, so the minimax starts there.
    num_hard = 0;
  }
  Program4(planes, num_hard, fail, max_speed, &v);
  return v;
}

Vec3 TurnDirection(const Vec3& x, const Vec3& v, const Vec3& v_other) {
  const double dist = x.norm();
  if (!(dist > 0.0)) return Vec3::UnitY();
  const Vec3 axis = x / dist;
  const Vec3 w_rel = v - v_other;
  const Vec3 across = w_rel - w_rel.dot(axis) * axis;
  const double across_len = across.norm();
  if (across_len > 1e-9 * std::max(1.0, w_rel.norm())) return across / across_len;
  // Head-on: axis x (v + v_other) changes sign with the axis and turns with the encounter.
  const Vec3 sum = v + v_other;
  Vec3 e = axis.cross(sum);
  if (e.squaredNorm() <= 1e-18 * std::max(1.0, sum.squaredNorm())) e = Vec3::UnitZ().cross(axis);
  if (e.squaredNorm() < 1e-12) e = Vec3::UnitX().cross(axis);
  return e.normalized();
}

bool OnCollisionCourse(const Vec3& x, const Vec3& v, const Vec3& v_other, double R, double horizon) {
  const Vec3 w = v - v_other;
  const double w_sq = w.squaredNorm();
  const double t = w_sq > 0.0 ? std::clamp(x.dot(w) / w_sq, 0.0, horizon) : 0.0;
  return (x - t * w).squaredNorm() < R * R;
}

Plane ReciprocalPlane(const Vec3& x, const Vec3& v, const Vec3& v_other, double R, double horizon,
                      double responsibility, double dt) {
  const Vec3 w_rel = v - v_other;  // relative velocity of self w.r.t. the other
  const double dist_sq = x.squaredNorm();
  Vec3 n, u;
  if (dist_sq > R * R) {
    const double dist = std::sqrt(dist_sq);
    const Vec3 axis = x / dist;
    // Vector from the centre of the cut-off sphere (x / horizon, radius R / horizon) to w_rel.
    const Vec3 w = w_rel - x / horizon;
    const double w_sq = w.squaredNorm();
    const double w_dot_x = w.dot(x);
    if (w_dot_x < 0.0 && w_dot_x * w_dot_x > R * R * w_sq) {
      // Nearest boundary point on the cut-off sphere.
      const double w_len = std::sqrt(w_sq);
      n = w / w_len;
      u = (R / horizon - w_len) * n;
    } else {
      // Nearest boundary point on the cone's side: in the plane of the axis and w_rel, the leg
      // at angle alpha (sin alpha = R / dist) from the axis, outward normal e cos - axis sin.
      const double sin_a = R / dist;
      const double cos_a = std::sqrt(dist_sq - R * R) / dist;
      const Vec3 e = TurnDirection(x, v, v_other);
      n = e * cos_a - axis * sin_a;
      u = -w_rel.dot(n) * n;  // from w_rel to the leg, along its normal
    }
  } else {
    // Overlapping (within the combined radius): leave it within one step.
    const Vec3 w = w_rel - x / dt;
    const double w_len = w.norm();
    if (w_len > 1e-12) {
      n = w / w_len;
    } else if (dist_sq > 1e-24) {
      n = -x / std::sqrt(dist_sq);
    } else {
      n = Vec3::UnitZ();
    }
    u = (R / dt - w_len) * n;
  }
  Plane plane;
  plane.normal = n;
  plane.point = v + responsibility * u;
  return plane;
}

Plane StaticPlane(const Vec3& normal, double gap, double radius, double horizon) {
  Plane plane;
  plane.normal = normal;
  plane.point = normal * ((radius - gap) / horizon);
  return plane;
}

}  // namespace orca

// --- The controller -----------------------------------------------------------------------------

namespace {

PotentialConfig RouteConfig(const OrcaConfig& c) {
  PotentialConfig p;
  p.lower_pad_approach = c.lower_pad_approach;
  p.approach_radius = c.approach_radius;
  return p;
}

}  // namespace

OrcaController::OrcaController(OrcaConfig config, std::string name)
    : config_(std::move(config)), name_(std::move(name)), route_(RouteConfig(config_)) {
  config_.Validate();
}

double OrcaController::SensingRange(const core::Model& model) const {
  return config_.neighbor_dist ? *config_.neighbor_dist : model.config().sensing_range;
}

std::string OrcaController::Information(const core::Model& model) const {
  std::ostringstream s;
  s << "local sensing " << SensingRange(model)
    << " m (positions and velocities of the nearest " << config_.max_neighbors
    << " UAVs and NCEs) + the structure";
  return s.str();
}

Vec3 OrcaController::PreferredVelocity(const core::Model& model, const core::UavState& uav) const {
  bool final_leg = true;
  const Vec3 target = route_.CurrentTarget(model, uav, &final_leg);
  const Vec3 e = target - uav.p;
  const double d = e.norm();
  if (d < 1e-9) return Vec3::Zero();
  double speed = config_.speed_fraction * model.config().v_max;
  if (final_leg) {
    speed = std::min({speed, std::sqrt(2.0 * config_.braking_accel * d), config_.position_gain * d});
  }
  return e * (speed / d);
}

void OrcaController::Act(const core::Model& model, const core::EpisodeState& state, const core::Observation*,
                         std::vector<Vec3>* actions) {
  const core::ScenarioConfig& c = model.config();
  thread_local core::WorldView world;
  world.Reset(model);
  // With a real link every UAV has its own view of the others; otherwise one for all.
  const bool per_uav = state.link.enabled();
  if (!per_uav) world.Update(state);
  const double range = SensingRange(model);
  const double tau = config_.time_horizon, tau_o = config_.time_horizon_obstacles;
  std::vector<std::pair<double, const core::Entity*>> near;
  for (std::size_t i = 0; i < state.uavs.size(); ++i) {
    const core::UavState& u = state.uavs[i];
    if (!u.active()) continue;
    if (per_uav) world.UpdateAsSeenBy(state, static_cast<int>(i));
    Vec3 preferred = PreferredVelocity(model, u);

    // Moving neighbours by surface gap, nearest first.
    near.clear();
    auto consider = [&](const core::Entity& o) {
      const double gap = core::WorldView::SurfaceGap(o, (o.p - u.p).norm());
      if (gap <= range) near.emplace_back(gap, &o);
    };
    for (const core::Entity& o : world.uavs()) {
      if (o.index != static_cast<int>(i)) consider(o);
    }
    for (const core::Entity& o : world.nces()) consider(o);
    std::stable_sort(near.begin(), near.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    if (static_cast<int>(near.size()) > config_.max_neighbors) near.resize(config_.max_neighbors);

    // Turn consistently past whatever is on a collision course.
    if (config_.sidestep_speed > 0.0) {
      for (const auto& [gap, o] : near) {
        const Vec3 x = o->p - u.p;
        const double horizon = o->type == core::EntityType::kUav ? tau : tau_o;
        if (orca::OnCollisionCourse(x, u.v, o->v, o->threshold + config_.margin, horizon)) {
          preferred += config_.sidestep_speed * orca::TurnDirection(x, u.v, o->v);
        }
      }
    }

    // Hard half-spaces first (structure, airspace walls, NCEs), then the reciprocal ones (UAVs).
    planes_.clear();
    for (const core::Entity& o : world.structure()) {
      const geometry::SurfacePoint sp = geometry::NearestSurfacePoint(u.p, *o.shape);
      if (core::WorldView::SurfaceGap(o, sp.signed_distance) > range) continue;
      Vec3 away = u.p - sp.nearest_point;
      const double len = away.norm();
      if (len < 1e-12) continue;  // on the surface: no direction (a collision already)
      away /= len;
      if (sp.signed_distance < 0.0) away = -away;
      planes_.push_back(orca::StaticPlane(away, sp.signed_distance, o.threshold + config_.margin, tau_o));
    }
    if (config_.airspace_walls) {
      for (int k = 0; k < 3; ++k) {
        const double below = u.p[k] - c.airspace_lo[k], above = c.airspace_hi[k] - u.p[k];
        if (below <= range) planes_.push_back(orca::StaticPlane(Vec3::Unit(k), below, config_.margin, tau_o));
        if (above <= range) planes_.push_back(orca::StaticPlane(-Vec3::Unit(k), above, config_.margin, tau_o));
      }
    }
    for (const auto& [gap, o] : near) {
      if (o->type != core::EntityType::kNce) continue;
      planes_.push_back(orca::ReciprocalPlane(o->p - u.p, u.v, o->v, o->threshold + config_.margin, tau_o,
                                              1.0, c.dt));
    }
    const std::size_t num_hard = planes_.size();
    for (const auto& [gap, o] : near) {
      if (o->type != core::EntityType::kUav) continue;
      planes_.push_back(orca::ReciprocalPlane(o->p - u.p, u.v, o->v, o->threshold + config_.margin, tau,
                                              0.5, c.dt));
    }

    bool feasible = true;
    Vec3 v_new = orca::SolveLinearProgram(planes_, num_hard, c.v_max, preferred, &feasible);
    ++stats_.uav_steps;
    stats_.planes += static_cast<std::int64_t>(planes_.size());
    if (!feasible) {
      ++stats_.infeasible;
      std::size_t hard_ok = 0;
      for (std::size_t k = 0; k < num_hard; ++k) hard_ok += orca::Violation(planes_[k], v_new) <= 1e-9;
      stats_.all_soft += hard_ok < num_hard;
    }
    if (!std::isfinite(v_new.x()) || !std::isfinite(v_new.y()) || !std::isfinite(v_new.z())) {
      v_new = Vec3::Zero();  // numerical trouble: brake
    }
    // The double integrator reaches v_new in one step if |v_new - v| <= a_max dt; otherwise it
    // moves towards it at a_max (the horizons leave room for that, see the header).
    Vec3 a = (v_new - u.v) / c.dt;
    const double norm = a.norm();
    if (norm > c.a_max) {
      a *= c.a_max / norm;
      ++stats_.clipped;
    }
    (*actions)[i] = a;
  }
}

void OrcaController::WriteStats(nlohmann::json* out) const {
  nlohmann::json& j = *out;
  j["orca_params"] = OrcaParamsJson(config_);
  j["uav_steps"] = stats_.uav_steps;
  j["infeasible_steps"] = stats_.infeasible;
  j["infeasible_with_obstacle_conflict"] = stats_.all_soft;
  j["clipped_steps"] = stats_.clipped;
  j["mean_half_spaces"] = stats_.uav_steps > 0 ? double(stats_.planes) / double(stats_.uav_steps) : 0.0;
}

}  // namespace vp::planners
