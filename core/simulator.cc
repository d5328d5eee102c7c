#include "core/simulator.h"

#include "base/config_reader.h"
#include "core/world_view.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace vp::core {
namespace {

// Commands at the limit up to rounding are not penalised (a policy that outputs a_max * unit
// vector must not pay for the last bit of a floating-point norm).
constexpr double kLimitTolerance = 1e-9;

constexpr int kMissionStream = 0;
constexpr int kNceStream = 1;

Vec3 DrawWaypoint(const Model& model, Rng* rng) {
  const ScenarioConfig& c = model.config();
  Vec3 w;
  for (int i = 0; i < 3; ++i) {
    w[i] = rng->Uniform(c.airspace_lo[i] + c.nce_radius, c.airspace_hi[i] - c.nce_radius);
  }
  return w;
}

// Moves an NCE exactly speed * dt along its waypoint path, turning at waypoints.
void StepNce(const Model& model, NceState* nce, Rng* rng) {
  const ScenarioConfig& c = model.config();
  const Vec3 start = nce->p;
  double remaining = c.nce_speed * c.dt;
  for (int turn = 0; turn < 8 && remaining > 0.0; ++turn) {
    const Vec3 d = nce->waypoint - nce->p;
    const double dist = d.norm();
    if (dist <= remaining) {
      nce->p = nce->waypoint;
      remaining -= dist;
      nce->waypoint = DrawWaypoint(model, rng);
    } else {
      nce->p += d * (remaining / dist);
      remaining = 0.0;
    }
  }
  nce->v = (nce->p - start) / c.dt;
}

bool Finite(const Vec3& a) { return std::isfinite(a.x()) && std::isfinite(a.y()) && std::isfinite(a.z()); }

}  // namespace

const char* ToString(MissionType type) {
  return type == MissionType::kLanding ? "landing" : "takeoff";
}
const char* ToString(UavStatus status) {
  switch (status) {
    case UavStatus::kActive: return "active";
    case UavStatus::kSuccess: return "success";
    case UavStatus::kCollided: return "collision";
    case UavStatus::kTimeout: return "timeout";
  }
  return "?";
}
const char* ToString(CollisionKind kind) {
  switch (kind) {
    case CollisionKind::kNone: return "none";
    case CollisionKind::kUav: return "uav";
    case CollisionKind::kStructure: return "structure";
    case CollisionKind::kNce: return "nce";
  }
  return "?";
}
const char* ToString(EventType type) {
  switch (type) {
    case EventType::kSuccess: return "success";
    case EventType::kCollision: return "collision";
    case EventType::kBoundary: return "boundary";
  }
  return "?";
}

std::uint64_t EpisodeStreamSeed(std::uint64_t seed, std::int64_t episode, int stream) {
  return DeriveSeed(seed, static_cast<std::uint64_t>(episode), static_cast<std::uint64_t>(stream));
}

KinematicStep IntegrateUav(const ScenarioConfig& config, const Vec3& p, const Vec3& v,
                           const Vec3& a_command) {
  KinematicStep out;
  Vec3 a = a_command;
  const double a_norm = a.norm();
  if (a_norm > config.a_max) {
    a *= config.a_max / a_norm;
    out.limit_exceeded = a_norm > config.a_max * (1.0 + kLimitTolerance);
  }
  Vec3 v_next = v + config.dt * a;
  const double speed = v_next.norm();
  if (speed > config.v_max) {
    // Projecting v_next onto the speed ball never lengthens the applied acceleration.
    v_next *= config.v_max / speed;
    a = (v_next - v) / config.dt;
    out.limit_exceeded |= speed > config.v_max * (1.0 + kLimitTolerance);
  }
  out.v_next = v_next;
  out.a_applied = a;
  out.p_next = p + config.dt * 0.5 * (v + v_next);
  return out;
}

namespace {

// The curriculum start (scenario `uav.start_radius`): each UAV is moved to a point drawn at a
// distance in [eps_dis, start_radius] of its destination, in a uniform direction, inside the
// airspace and clear of the structure and of the UAVs placed before it by 0.1 m beyond the
// collision thresholds. Drawn from the mission stream after the missions, so a radius of 0
// leaves every paper episode's bytes as they were. A UAV with no clear point in 1000 draws
// keeps the paper's start.
void PlaceStartsNearDestinations(const Model& model, Rng* rng, EpisodeState* state) {
  const ScenarioConfig& c = model.config();
  constexpr double kMargin = 0.1;  // m beyond the collision thresholds
  const double lo = std::min(c.eps_dis, c.start_radius);
  for (std::size_t i = 0; i < state->uavs.size(); ++i) {
    UavState& u = state->uavs[i];
    for (int attempt = 0; attempt < 1000; ++attempt) {
      Vec3 dir(rng->Normal(), rng->Normal(), rng->Normal());
      const double n = dir.norm();
      if (!(n > 1e-9)) continue;
      const Vec3 p = u.mission.destination + dir * (rng->Uniform(lo, c.start_radius) / n);
      bool clear = c.InAirspace(p) &&
                   model.structure().PointDistance(p).signed_distance > model.structure_threshold() + kMargin;
      for (std::size_t j = 0; clear && j < i; ++j) {
        clear = (p - state->uavs[j].p).norm() > model.uav_uav_threshold() + kMargin;
      }
      if (clear) {
        u.mission.start = p;
        u.p = p;
        break;
      }
    }
  }
}

}  // namespace

void ResetEpisode(const Model& model, std::uint64_t seed, std::int64_t episode,
                  EpisodeState* state) {
  const ScenarioConfig& c = model.config();
  const auto& pads = model.structure().pads();
  const auto& points = model.structure().region_points();
  state->seed = seed;
  state->episode = episode;
  state->t = 0;
  state->done = false;
  state->num_active = c.num_uavs;
  state->non_finite_actions = 0;
  state->uavs.assign(c.num_uavs, UavState{});
  state->nces.assign(c.num_nces, NceState{});

  // Missions: each UAV gets a distinct pad and a distinct region-A point, so no two UAVs
  // share a start or an end point.
  Rng rng(EpisodeStreamSeed(seed, episode, kMissionStream));
  std::vector<int> pad_order(pads.size()), point_order(points.size());
  std::iota(pad_order.begin(), pad_order.end(), 0);
  std::iota(point_order.begin(), point_order.end(), 0);
  rng.Shuffle(pad_order.begin(), pad_order.end());
  rng.Shuffle(point_order.begin(), point_order.end());
  for (int i = 0; i < c.num_uavs; ++i) {
    UavState& u = state->uavs[i];
    Mission& m = u.mission;
    m.type = rng.Uniform() < c.landing_probability ? MissionType::kLanding : MissionType::kTakeoff;
    m.pad = pad_order[i];
    m.region_point = point_order[i];
    const Vec3& pad_point = pads[m.pad].landing_point;
    const Vec3& region_point = points[m.region_point];
    m.start = m.type == MissionType::kLanding ? region_point : pad_point;
    m.destination = m.type == MissionType::kLanding ? pad_point : region_point;
    u.p = m.start;
  }
  if (c.start_radius > 0.0) PlaceStartsNearDestinations(model, &rng, state);

  // NCEs: uniform in the airspace, clear of every UAV start by the collision threshold.
  state->nce_rng.Seed(EpisodeStreamSeed(seed, episode, kNceStream));
  const double clearance = model.uav_nce_threshold();
  for (NceState& n : state->nces) {
    for (int attempt = 0;; ++attempt) {
      n.p = DrawWaypoint(model, &state->nce_rng);
      bool clear = true;
      for (const UavState& u : state->uavs) clear &= (n.p - u.p).norm() > clearance;
      if (clear) break;
      if (attempt > 10000) {
        throw io::ConfigError("scenario '" + c.name +
                              "': no NCE start position clear of the UAV starts");
      }
    }
    n.waypoint = DrawWaypoint(model, &state->nce_rng);
  }
  state->link.Reset(model, *state);
}

void Step(const Model& model, const std::vector<Vec3>& actions, EpisodeState* state,
          StepResult* result) {
  const ScenarioConfig& c = model.config();
  const RewardConfig& rw = c.reward;
  const int n = static_cast<int>(state->uavs.size());
  if (static_cast<int>(result->rewards.size()) != n) {
    result->rewards.resize(n);
    result->applied.resize(n);
    result->limit_exceeded.resize(n);
    result->was_active.resize(n);
  }
  result->events.clear();

  // 1. Kinematics of every active UAV.
  for (int i = 0; i < n; ++i) {
    UavState& u = state->uavs[i];
    result->rewards[i] = 0.0;
    result->applied[i].setZero();
    result->limit_exceeded[i] = 0;
    result->was_active[i] = u.active();
    if (!u.active()) continue;
    Vec3 a = actions[i];
    if (!Finite(a)) {
      ++state->non_finite_actions;
      a.setZero();
    }
    const KinematicStep ks = IntegrateUav(c, u.p, u.v, a);
    const double before = (u.p - u.mission.destination).norm();
    u.p = ks.p_next;
    u.v = ks.v_next;
    result->applied[i] = ks.a_applied;
    result->limit_exceeded[i] = ks.limit_exceeded;
    double r = rw.step;
    if (ks.limit_exceeded) r += rw.limit;
    if ((u.p - u.mission.destination).norm() < before) r += rw.progress;
    result->rewards[i] = rw.unit == RewardUnit::kPerSecond ? r * c.dt : r;
  }

  // 2. NCEs move on their own.
  for (NceState& nce : state->nces) StepNce(model, &nce, &state->nce_rng);
  ++state->t;

  // 3. Collisions at the new positions, against the world after the move (the UAVs active at
  //    the start of the step, every NCE, the structure): per UAV the deepest one (smallest
  //    margin) counts.
  thread_local WorldView world;
  world.Reset(model);
  world.Update(*state, &result->was_active);
  // Scratch kept in the result would need more fields; a fixed-capacity local is enough.
  constexpr double kNoCollision = 1e300;
  double margin_buf[64];
  std::vector<double> margin_heap;
  double* margin = margin_buf;
  if (n > 64) {
    margin_heap.assign(n, kNoCollision);
    margin = margin_heap.data();
  }
  for (int i = 0; i < n; ++i) margin[i] = kNoCollision;
  auto note = [&](int i, double m, CollisionKind kind, int with) {
    if (m <= 0.0 && m < margin[i]) {
      margin[i] = m;
      state->uavs[i].collision = kind;
      state->uavs[i].partner = with;
    }
  };
  const std::vector<Entity>& uavs = world.uavs();
  for (std::size_t a = 0; a < uavs.size(); ++a) {
    const int i = uavs[a].index;
    UavState& u = state->uavs[i];
    double sd = 0.0;
    if (const Entity* s = world.NearestStructure(u.p, &sd)) {
      u.min_clearance = std::min(u.min_clearance, WorldView::SurfaceGap(*s, sd));
      note(i, sd - s->threshold, CollisionKind::kStructure, s->index);
    }
    for (const Entity& o : world.nces()) {
      const double d = WorldView::CentreDistance(o, u.p);
      u.min_clearance = std::min(u.min_clearance, WorldView::SurfaceGap(o, d));
      note(i, d - o.threshold, CollisionKind::kNce, o.index);
    }
    for (std::size_t b = a + 1; b < uavs.size(); ++b) {
      const Entity& o = uavs[b];
      const double d = WorldView::CentreDistance(o, u.p);
      const double gap = WorldView::SurfaceGap(o, d);
      u.min_clearance = std::min(u.min_clearance, gap);
      state->uavs[o.index].min_clearance = std::min(state->uavs[o.index].min_clearance, gap);
      note(i, d - o.threshold, CollisionKind::kUav, o.index);
      note(o.index, d - o.threshold, CollisionKind::kUav, i);
    }
  }

  // 4. Boundary, then mission ends (a collision wins over a simultaneous success).
  for (int i = 0; i < n; ++i) {
    if (!result->was_active[i]) continue;
    UavState& u = state->uavs[i];
    const bool outside = (u.p.array() < c.airspace_lo.array()).any() ||
                         (u.p.array() > c.airspace_hi.array()).any();
    if (outside) {
      if (rw.boundary_per == BoundaryPenalty::kEveryStep || !u.outside) result->rewards[i] += rw.boundary;
      if (!u.outside) {
        ++u.boundary_exits;
        result->events.push_back({EventType::kBoundary, i, CollisionKind::kNone, -1});
      }
    }
    u.outside = outside;
    if (margin[i] <= 0.0) {
      u.status = UavStatus::kCollided;
      u.end_step = state->t;
      result->rewards[i] += rw.collision;
      result->events.push_back({EventType::kCollision, i, u.collision, u.partner});
    } else if ((u.p - u.mission.destination).norm() <= c.eps_dis && u.v.norm() <= c.eps_spd) {
      u.status = UavStatus::kSuccess;
      u.end_step = state->t;
      result->rewards[i] += rw.success;
      result->events.push_back({EventType::kSuccess, i, CollisionKind::kNone, -1});
    }
  }

  // 5. Timeout and episode end.
  int active = 0;
  for (int i = 0; i < n; ++i) {
    UavState& u = state->uavs[i];
    if (u.active() && state->t >= c.horizon_steps) {
      u.status = UavStatus::kTimeout;
      u.end_step = state->t;
    }
    active += u.active();
    u.episode_reward += result->rewards[i];
  }
  state->num_active = active;
  state->done = active == 0;
  result->done = state->done;

  // 6. The edge's picture of this step goes out over the link (nothing when it is ideal).
  if (state->link.enabled()) state->link.Broadcast(*state);
}

}  // namespace vp::core
