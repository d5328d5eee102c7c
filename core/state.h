#pragma once
/// The mutable per-episode state built from a Model (MuJoCo's model/data split): positions,
/// velocities, missions, outcomes, NCE waypoints and the environment's own RNG.

#include "base/rng.h"
#include "core/link.h"
#include "core/scenario.h"

#include <cstdint>
#include <vector>

namespace vp::core {

enum class MissionType : std::uint8_t { kLanding, kTakeoff };
enum class UavStatus : std::uint8_t { kActive, kSuccess, kCollided, kTimeout };
/// What a UAV collided with (kNone unless status == kCollided).
enum class CollisionKind : std::uint8_t { kNone, kUav, kStructure, kNce };

const char* ToString(MissionType type);
const char* ToString(UavStatus status);
const char* ToString(CollisionKind kind);

struct Mission {
  MissionType type = MissionType::kLanding;
  Vec3 start = Vec3::Zero();        ///< m
  Vec3 destination = Vec3::Zero();  ///< m
  int pad = -1;           ///< index into structure().pads(): the end pad (landing) or start pad
  int region_point = -1;  ///< index into structure().region_points()
};

struct UavState {
  Vec3 p = Vec3::Zero();  ///< position, m
  Vec3 v = Vec3::Zero();  ///< velocity, m/s
  Mission mission;
  UavStatus status = UavStatus::kActive;
  CollisionKind collision = CollisionKind::kNone;
  int partner = -1;       ///< the other UAV, the NCE or the structure component
  int end_step = -1;      ///< step count at which the mission ended (arrival time = end_step dt)
  bool outside = false;   ///< centre currently outside the airspace
  int boundary_exits = 0;
  double min_clearance = 1e9;  ///< min surface distance to any UAV, NCE or component so far, m
  double episode_reward = 0.0;
  bool active() const { return status == UavStatus::kActive; }
};

/// A non-cooperative entity on the random waypoint model.
struct NceState {
  Vec3 p = Vec3::Zero();         ///< m
  Vec3 v = Vec3::Zero();         ///< velocity over the last step, m/s
  Vec3 waypoint = Vec3::Zero();  ///< current target, m
};

struct EpisodeState {
  std::uint64_t seed = 0;
  std::int64_t episode = 0;
  int t = 0;                  ///< steps taken
  bool done = false;
  int num_active = 0;
  std::vector<UavState> uavs;
  std::vector<NceState> nces;
  Rng nce_rng;                ///< NCE waypoints only, so NCE paths never depend on the UAVs
  /// The edge link of the episode (core/link.h): what each UAV has heard of the others and the
  /// commands in flight. Reset and broadcast by the simulator; disabled (empty) when ideal.
  EdgeLink link;
  /// Numerical trouble, counted not thrown: actions with NaN/Inf (the UAV hovered).
  std::int64_t non_finite_actions = 0;
};

}  // namespace vp::core
