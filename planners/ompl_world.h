#pragma once
/// What the OMPL planners plan in, without OMPL: committed plans as space-time trajectories,
/// predicted moving spheres (NCEs, UAVs without a plan), the space-time validity rule shared by
/// the planner and the controller's plan re-checks, and the mission route that guides sampling.
///
/// Time is a step index (absolute, like EpisodeState::t); step s is at s * dt seconds.

#include "core/scenario.h"
#include "core/state.h"
#include "core/world_view.h"
#include "geometry/occupancy.h"

#include <vector>

namespace vp::planners {

using core::Vec3;

/// A plan in absolute time: the state at steps start_step .. end_step() and the acceleration
/// command between consecutive steps. Flying a[k] from (p[k], v[k]) with core::IntegrateUav
/// gives exactly (p[k + 1], v[k + 1]).
struct Trajectory {
  int start_step = 0;          ///< absolute step of p[0], v[0]
  int ramp_origin = 0;         ///< step its margins ramp up from (SpaceTimeChecker::RampOrigin)
  std::vector<Vec3> p;         ///< positions, m, world frame (size N + 1)
  std::vector<Vec3> v;         ///< velocities, m/s (size N + 1)
  std::vector<Vec3> a;         ///< commanded accelerations, m/s^2 (size N)
  bool reaches_goal = false;   ///< the last state satisfies the mission's success rule

  bool empty() const { return p.empty(); }
  int end_step() const { return start_step + static_cast<int>(a.size()); }
  /// Index into p/v of absolute step `step`, clamped to [0, N].
  int Index(int step) const;
};

/// A sphere at constant velocity from an observed state; its radius grows with prediction time.
struct MovingSphere {
  Vec3 p0 = Vec3::Zero();     ///< centre at origin_step, m
  Vec3 v0 = Vec3::Zero();     ///< velocity, m/s
  int origin_step = 0;
  double threshold = 0.0;     ///< UAV centre distance that is a collision: r_uav + r + delta, m
  double margin = 0.0;        ///< safety margin on top of the threshold (ramped), m
  double inflation_rate = 0.0;  ///< m/s of prediction time
  double inflation_max = 0.0;   ///< m

  Vec3 PositionAt(int step, double dt) const { return p0 + v0 * ((step - origin_step) * dt); }
  double InflationAt(int step, double dt) const;
};

/// Everything one UAV's plan must avoid besides the static structure.
struct DynamicObstacles {
  /// Other UAVs' committed plans (not owned). Past its end a plan that reaches its goal is gone
  /// (the UAV's mission is over); otherwise the UAV is assumed to hold its last position.
  std::vector<const Trajectory*> uav_plans;
  std::vector<MovingSphere> spheres;  ///< NCE predictions, UAVs without a plan
};

/// Safety margins on top of the simulator's collision thresholds (made from an OmplConfig by
/// MarginsOf in ompl_planner.h). Spheres carry their own margin (MovingSphere::margin).
struct Margins {
  double structure = 0.0;  ///< m, around every structure component
  double uav = 0.0;        ///< m, between UAVs
  /// A plan that starts inside a margin (but not in collision) gets its margins growing from 0
  /// to full over this many steps, so it can leave; other plans have full margins throughout.
  int ramp_steps = 0;
};

/// The space-time validity rule. Structure: the OctoMap occupancy is the fast conservative
/// pre-check (a free voxel is farther than its inflation from every component), the closed-form
/// distance is the verdict, with the simulator's threshold r + delta plus the margin. Dynamic
/// obstacles: the simulator's thresholds plus margins, at the same step. Airspace: inside the box.
class SpaceTimeChecker {
 public:
  /// `occupancy` must be inflated by at least r + delta + margins.structure; both must outlive this.
  SpaceTimeChecker(const core::Model& model, const geometry::StructureOccupancy& occupancy,
                   const Margins& margins);

  /// Share of the margins in force at `step` for a plan whose ramp starts at `ramp_origin`, [0, 1].
  double RampFactor(int step, int ramp_origin) const;
  /// Ramp origin of a plan starting at (p, step): `step` if p is inside a margin, else early
  /// enough that the full margins apply from the first state on.
  int RampOrigin(const Vec3& p, int step, const DynamicObstacles& obstacles) const;

  /// True if a UAV centre at `p` keeps the structure threshold plus `margin` (m). The occupancy
  /// tree answers most queries; the closed form decides the rest.
  bool StructureValid(const Vec3& p, double margin) const;
  bool InAirspace(const Vec3& p) const;

  /// The verdict for a UAV centre at `p` at absolute `step`: airspace, structure and every
  /// obstacle with `scale` (in [0, 1]) times the ramped margins.
  bool IsValid(const Vec3& p, int step, const DynamicObstacles& obstacles, int ramp_origin,
               double scale = 1.0) const;

  /// First absolute step in (from_step, end] at which `plan` is invalid (with its own ramp), or -1.
  int FirstConflict(const Trajectory& plan, int from_step, const DynamicObstacles& obstacles,
                    double scale) const;

  /// Smallest surface gap between the UAV sphere and the structure or any obstacle at `step`,
  /// m (negative = overlap). What OMPL's Benchmark reports as clearance.
  double Clearance(const Vec3& p, int step, const DynamicObstacles& obstacles) const;

 private:
  const core::Model* model_;
  const geometry::StructureOccupancy* occupancy_;
  Margins margins_;
  core::WorldView world_;  ///< the structure entities (the checker never updates moving ones)
};

/// Occupancy options for a SpaceTimeChecker with these margins (inflation r + delta + margin).
geometry::OccupancyOptions CheckerOccupancyOptions(const core::Model& model, const Margins& margins);

/// The reference route of a mission, a polyline from its start to its destination: straight for
/// uncovered pads; for pads under another pad (planners::PadApproachPoint) a vertical leg at
/// `approach_radius` from the spine axis between the pad's height and `safe_altitude`, entered
/// and left above the structure, and a sideways leg into the corridor under the upper layer.
std::vector<Vec3> MissionRoute(const core::Model& model, const core::Mission& mission,
                               double approach_radius, double safe_altitude);

/// Lowest altitude at which a UAV centre is clear of the whole structure with `margin`, m.
double SafeAltitude(const core::Model& model, double margin);

/// Follows a route polyline: pure pursuit with a speed profile that slows for corners and stops
/// at the end. Used as the heuristic the planners' samplers lean on.
class RouteGuide {
 public:
  RouteGuide(std::vector<Vec3> route, const core::ScenarioConfig& config, double cruise_speed);

  double length() const { return cumulative_.back(); }  ///< m
  /// Arc length of the route point nearest to `p`, m.
  double Project(const Vec3& p) const;
  Vec3 PointAt(double s) const;
  Vec3 DirectionAt(double s) const;  ///< unit tangent (zero for a one-point route)
  /// Reference speed at arc length s: cruise, slower towards corners and the end, m/s.
  double SpeedAt(double s) const;
  /// Acceleration command following the route from (p, v), |a| <= a_max, m/s^2.
  Vec3 Acceleration(const Vec3& p, const Vec3& v) const;

 private:
  std::vector<Vec3> route_;
  std::vector<double> cumulative_;  ///< arc length at each vertex
  std::vector<bool> corner_;        ///< vertex where the route turns (slow down)
  double cruise_speed_;
  double a_max_;
  double v_max_;
};

}  // namespace vp::planners
