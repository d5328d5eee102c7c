#pragma once
/// `orca`: Optimal Reciprocal Collision Avoidance in 3-D (van den Berg, Guy, Lin, Manocha,
/// "Reciprocal n-body collision avoidance", ISRR 2011), flown on the double-integrator UAVs.
///
/// Per UAV per step:
///   1. a preferred velocity towards the UAV's current target (its destination, or the side
///      column of a covered lower pad, as `potential` routes it), braking to stop at the
///      destination, plus a small sidestep for each neighbour on a collision course (a
///      deterministic version of the paper's perturbation against symmetric deadlocks);
///   2. one half-space of admissible velocities per neighbour:
///      - other UAVs within `neighbor_dist`: the ORCA half-space of their truncated velocity
///        obstacle (horizon `time_horizon`), each UAV taking half the responsibility;
///      - NCEs within range: the same velocity obstacle with full responsibility (they do not
///        reciprocate), horizon `time_horizon_obstacles`;
///      - structure components within range: the half-space bounded by the tangent plane of the
///        inflated solid at its nearest point, reached no sooner than `time_horizon_obstacles`;
///   3. the velocity nearest the preferred one in all half-spaces and the speed ball |v| <= v_max
///      (one 3-D linear program, planners/orca.cc); when they have no common point, the velocity
///      that minimises the largest violation of the UAV half-spaces while keeping the structure
///      and NCE half-spaces (and, if even those conflict, of all of them);
///   4. the acceleration that reaches that velocity in one step, a = (v_new - v) / dt, clipped to
///      a_max.
///
/// ORCA chooses velocities; the simulator integrates accelerations bounded by a_max. Along the
/// boundary of an obstacle half-space the approach speed s to a gap g is s = g / tau, which needs a
/// deceleration s / tau <= v_max / tau: with tau >= v_max / a_max (1 s in the paper scenario) the
/// UAV can follow it, so the horizons' defaults are at least that.
///
/// Decentralised: each UAV reads the others (positions and velocities) through
/// WorldView::UpdateAsSeenBy within its sensing range, so it runs onboard and works under the
/// edge link and inside the safety layer. Stateless apart from its statistics.

#include "core/controller.h"
#include "planners/reactive.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vp::planners {

struct OrcaConfig {
  /// Surface distance within which other UAVs, NCEs and structure components are considered, m;
  /// empty: the scenario's `sensing_range` (3 m in the paper scenario).
  std::optional<double> neighbor_dist;
  int max_neighbors = 10;               ///< nearest UAVs and NCEs considered (structure: all in range)
  double time_horizon = 2.0;            ///< s, ORCA horizon against other UAVs
  double time_horizon_obstacles = 1.0;  ///< s, horizon against the structure and the NCEs
  double margin = 0.05;                 ///< m added to every collision threshold
  double speed_fraction = 0.9;          ///< preferred cruise speed as a share of v_max
  double braking_accel = 0.6;           ///< m/s^2 of the stopping profile at the destination
  double position_gain = 1.0;           ///< 1/s: preferred speed = gain * distance near the destination
  /// m/s added to the preferred velocity along TurnDirection() of every UAV or NCE on a collision
  /// course within its horizon: ORCA's half-spaces alone only slow a perfectly symmetric
  /// encounter down (a deadlock, the paper's examples perturb the preferred velocity at random);
  /// this turns both agents of a pair consistently. 0: pure ORCA.
  double sidestep_speed = 0.1;
  /// Treat the faces of the airspace box as static obstacles (within range, reached at the
  /// margin no sooner than time_horizon_obstacles): leaving it is penalised, not a collision.
  bool airspace_walls = true;
  bool lower_pad_approach = true;       ///< route covered-pad missions through a side column
  double approach_radius = 1.9;         ///< m from the spine axis of that column

  /// Throws io::ConfigError("<field>: value <v> <rule>") for the first invalid field.
  void Validate() const;
};

/// Parses "orca[,key=value...]", e.g. "orca,time_horizon=3,margin=0.1". Throws io::ConfigError
/// for an unknown key, a key given twice or a bad value; the result is validated.
OrcaConfig ParseOrcaControllerName(const std::string& name);
/// Sets one field by name from text; throws io::ConfigError for an unknown key or a bad value.
void SetOrcaConfigField(const std::string& key, const std::string& value, OrcaConfig* config);
/// Every settable field by name with its value (summary.json `controller_stats.orca_params`).
nlohmann::json OrcaParamsJson(const OrcaConfig& config);
/// One line per field (for --help).
std::string OrcaParamsHelp();
/// The same as a Markdown table (`vertiport params --markdown orca`).
std::string OrcaParamsMarkdown();

namespace orca {

using core::Vec3;

/// A half-space of velocities: v is admissible when normal . (v - point) >= 0 (unit normal).
struct Plane {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
};

/// How far v lies outside `plane`, m/s (<= 0: admissible).
inline double Violation(const Plane& plane, const Vec3& v) { return plane.normal.dot(plane.point - v); }

/// The velocity in the ball |v| <= max_speed nearest `preferred` that satisfies every plane.
/// If there is none (`*feasible` = false), the velocity in the ball that minimises the largest
/// violation of planes[num_hard..] while satisfying planes[0, num_hard); if those conflict too,
/// the one that minimises the largest violation of all planes. `feasible` may be null.
Vec3 SolveLinearProgram(const std::vector<Plane>& planes, std::size_t num_hard, double max_speed,
                        const Vec3& preferred, bool* feasible = nullptr);

/// The ORCA half-space of an agent at velocity `v` against a sphere at relative position
/// `relative_position` (other - self) moving at `v_other`: the velocity obstacle of the combined
/// radius truncated at `horizon`, the agent taking `responsibility` (1/2 reciprocal, 1 for an
/// entity that does not reciprocate) of the smallest change that leaves it. Already overlapping
/// (|relative_position| <= combined_radius): the change that separates them within `dt`.
/// The boundary point is taken on the side TurnDirection() gives.
Plane ReciprocalPlane(const Vec3& relative_position, const Vec3& v, const Vec3& v_other,
                      double combined_radius, double horizon, double responsibility, double dt);

/// The unit direction perpendicular to `relative_position` in which the agent passes the other:
/// the part of the relative velocity v - v_other across the line of centres; for a head-on
/// approach (none: the nearest boundary point of the velocity obstacle is not unique)
/// relative_position x (v + v_other), or z x relative_position when that vanishes too. It changes
/// sign when the two agents swap roles, so both turn the same way, and it turns with the
/// encounter (a rotated encounter resolves rotated).
Vec3 TurnDirection(const Vec3& relative_position, const Vec3& v, const Vec3& v_other);

/// Whether the spheres (combined radius R) meet within `horizon` at the current velocities.
bool OnCollisionCourse(const Vec3& relative_position, const Vec3& v, const Vec3& v_other, double R,
                       double horizon);

/// The half-space of a static obstacle seen from a centre at (signed) distance `gap` to its
/// nearest surface point, `normal` the unit direction from that point to the centre: reach the
/// obstacle inflated by `radius` no sooner than `horizon`, normal . v >= (radius - gap) / horizon.
Plane StaticPlane(const Vec3& normal, double gap, double radius, double horizon);

}  // namespace orca

/// Figures for summary.json (`controller_stats`).
struct OrcaStats {
  std::int64_t uav_steps = 0;        ///< UAV commands computed
  std::int64_t infeasible = 0;       ///< of those, with no velocity in every half-space
  std::int64_t all_soft = 0;         ///< of those, structure / NCE half-spaces in conflict too
  std::int64_t planes = 0;           ///< half-spaces, summed over uav_steps
  std::int64_t clipped = 0;          ///< commands clipped to a_max
};

class OrcaController : public core::Controller {
 public:
  explicit OrcaController(OrcaConfig config = {}, std::string name = "orca");
  std::string name() const override { return name_; }
  core::Placement placement() const override { return core::Placement::kOnboard; }
  double SensingRange(const core::Model& model) const override;
  std::string Information(const core::Model& model) const override;
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<core::Vec3>* actions) override;
  void WriteStats(nlohmann::json* stats) const override;

  const OrcaConfig& config() const { return config_; }
  const OrcaStats& stats() const { return stats_; }
  /// The preferred velocity of `uav` (towards its current target, braking at the destination).
  core::Vec3 PreferredVelocity(const core::Model& model, const core::UavState& uav) const;

 private:
  OrcaConfig config_;
  std::string name_;
  PotentialController route_;  ///< its CurrentTarget: the side approach to covered pads
  OrcaStats stats_;
  std::vector<orca::Plane> planes_;  ///< scratch
};

}  // namespace vp::planners
