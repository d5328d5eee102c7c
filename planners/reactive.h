#pragma once
/// Reactive reference controllers, the first rows of the head-to-head table.
///   straight:  PD on a braking velocity profile straight to the destination, no avoidance.
///   potential: the same attraction plus repulsion from other UAVs, NCEs and structure
///              components (distances from the geometry kernel), with an approach waypoint
///              for lower pads so UAVs enter the corridor under the upper layer sideways.

#include "core/controller.h"

namespace vp::planners {

/// Velocity-tracking gains shared by the reactive controllers.
struct TrackingGains {
  double position_gain = 1.0;   ///< 1/s: desired speed = gain * distance near the goal
  double velocity_gain = 3.0;   ///< 1/s: a = gain * (v_desired - v)
  double cruise_speed = 0.9;    ///< m/s, <= v_max
  double braking_accel = 0.6;   ///< m/s^2 assumed for the stopping profile, < a_max
};

/// Acceleration that tracks the velocity `v_desired`, clipped to a_max.
core::Vec3 TrackVelocity(const core::ScenarioConfig& config, const TrackingGains& gains,
                         const core::Vec3& v, const core::Vec3& v_desired);
/// Desired velocity towards `goal`: cruise, then brake to stop at it (`stop == false`: no braking).
core::Vec3 ApproachVelocity(const TrackingGains& gains, const core::Vec3& p,
                            const core::Vec3& goal, bool stop);

class StraightController : public core::Controller {
 public:
  explicit StraightController(TrackingGains gains = {}) : gains_(gains) {}
  std::string name() const override { return "straight"; }
  std::string Information(const core::Model&) const override { return "own state only"; }
  /// Flies each UAV on its own state: onboard (the link changes nothing for it).
  core::Placement placement() const override { return core::Placement::kOnboard; }
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<core::Vec3>* actions) override;

 private:
  TrackingGains gains_;
};

struct PotentialConfig {
  TrackingGains gains;
  double uav_influence = 0.7;        ///< m of surface distance where UAVs start to repel
  double nce_influence = 0.9;        ///< m, NCEs (predicted 1 s ahead) repel from here
  double structure_influence = 0.12; ///< m, components repel from here (< the corridor's 0.2 m)
  double repulsion_speed = 1.2;      ///< m/s of repulsive velocity at contact
  double tangential_ratio = 0.5;     ///< sideways share of UAV-UAV repulsion (breaks symmetry)
  bool lower_pad_approach = true;    ///< route lower-pad missions through a side column
  double approach_radius = 1.9;      ///< m from the spine axis of that column
  double column_capture = 0.25;      ///< m: horizontally this close to the column = in it
  double corridor_height = 1.25;     ///< m: below this, inside the approach radius = in the corridor
  double waypoint_tolerance = 0.15;  ///< m
};

/// Stateless: the command depends on the current state only, so the controller can label any
/// state (DAgger) and needs no episode bookkeeping.
///
/// Decentralised: each UAV is repelled by the others as it knows them, so `potential` runs
/// onboard (others as last heard over the edge link, WorldView::UpdateAsSeenBy). Inside an
/// edge controller (the OMPL fallback) it runs at the edge and reads the current state.
class PotentialController : public core::Controller {
 public:
  explicit PotentialController(PotentialConfig config = {},
                               core::Placement placement = core::Placement::kOnboard)
      : config_(config), placement_(placement) {}
  std::string name() const override { return "potential"; }
  core::Placement placement() const override { return placement_; }
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<core::Vec3>* actions) override;

  /// Where UAV `uav` should head now, and whether that is its destination (brake there).
  /// Lower-pad missions go through a vertical column outside the vertiport: a landing UAV
  /// flies to the column, descends in it, then slides in under the upper layer; a takeoff UAV
  /// slides out to the column first, climbs in it, then heads for its destination.
  core::Vec3 CurrentTarget(const core::Model& model, const core::UavState& uav,
                           bool* is_destination) const;

 private:
  PotentialConfig config_;
  core::Placement placement_;
};

/// The approach waypoint of a pad, or none (upper pads are reached from above).
bool PadApproachPoint(const core::Model& model, int pad, double radius, core::Vec3* point);

}  // namespace vp::planners
