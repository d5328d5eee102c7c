#pragma once
/// `ompl:<PLANNER>`: flies every UAV of an episode on OMPL kinodynamic plans.
///
///  - BeginEpisode: prioritized planning. UAVs in a fixed order (takeoffs first, they clear the
///    pads; then landings; ties by UAV index) each plan against the plans before them, the
///    UAVs not planned yet (spheres where they are) and the NCE predictions.
///  - Act, every step: NCE predictions are renewed when an NCE leaves its prediction; every
///    committed plan is re-checked against the current obstacles (with a share of the margins,
///    so a plan is not dropped for a borderline change); a UAV replans when its plan conflicts,
///    has ended without success, or it has drifted from it, each replan within time_budget_s.
///  - Tracking: a = a_plan + Kp (p_plan - p) + Kd (v_plan - v) at the current step; on the plan
///    the feedback is exactly zero, so the simulator flies the plan bit for bit.
///  - Fallback: a UAV without a plan brakes (or follows the potential field) and retries every
///    retry_interval_steps, or at once when an NCE prediction changed; a plan that conflicts
///    only further ahead than keep_plan_s is flown on while replanning fails.
/// A plan starts from the state at the current step and is flown from that step on: the
/// simulator waits for Act(), and the budget keeps each replan inside the 100 ms control period.
/// Every query is seeded from (episode seed, episode, UAV, attempt); see ompl_planner.h for
/// what that makes reproducible. Statistics (planning times, replans per episode, failures,
/// fallbacks) go to summary.json under controller_stats.

#include "core/controller.h"
#include "planners/ompl_config.h"
#include "planners/ompl_planner.h"
#include "planners/reactive.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vp::planners {

class OmplController : public core::Controller {
 public:
  /// `name` is the command-line name (e.g. "ompl:SST"); `config` is validated (io::ConfigError).
  OmplController(const core::Model& model, std::string name, const OmplConfig& config);

  std::string name() const override { return name_; }
  std::string Information(const core::Model&) const override {
    return "full state + other UAVs' plans";
  }
  /// Plans at the edge: its commands cross the edge link.
  core::Placement placement() const override { return core::Placement::kEdge; }
  void BeginEpisode(const core::Model& model, const core::EpisodeState& state) override;
  void Act(const core::Model& model, const core::EpisodeState& state, const core::Observation* observation,
           std::vector<core::Vec3>* actions) override;
  void EndEpisode(const core::Model& model, const core::EpisodeState& state) override;
  void WriteStats(nlohmann::json* stats) const override;

  /// Counters over all episodes so far.
  struct Stats {
    std::vector<double> initial_times_s;  ///< per pre-flight plan
    std::vector<double> replan_times_s;   ///< per replan
    std::int64_t initial_solved = 0;
    std::int64_t replans_solved = 0;
    std::map<std::string, std::int64_t> replan_reasons;  ///< conflict, deviation, plan_end, retry
    std::map<std::string, std::int64_t> failures;        ///< by PlanStatus name, plus "exception"
    std::vector<std::string> failure_examples;           ///< first few failure messages
    std::int64_t fallback_events = 0;  ///< a UAV lost its plan and started braking / hovering
    std::int64_t fallback_steps = 0;   ///< UAV steps flown without a plan
    std::int64_t kept_plan_steps = 0;  ///< steps flown on a plan with a distant conflict
    std::int64_t nce_repredictions = 0;
    std::vector<int> replans_per_episode;
    std::vector<int> fallbacks_per_episode;
  };
  const Stats& stats() const { return stats_; }

 private:
  struct UavTrack {
    Trajectory plan;              ///< empty: no plan (fallback)
    int last_attempt_step = -1;   ///< step of the last planning attempt
    bool last_attempt_failed = false;
    int attempts = 0;             ///< planning attempts this episode (seeds)
  };

  DynamicObstacles ObstaclesFor(int uav, const core::EpisodeState& state) const;
  /// Plans UAV `uav` from its current state; true if a plan was committed.
  bool PlanUav(int uav, const core::EpisodeState& state, bool initial, const std::string& reason);
  /// Renews the NCE predictions an NCE has left; true if any changed.
  bool UpdatePredictions(const core::EpisodeState& state);
  void DropPlan(int uav);

  const core::Model* model_;
  std::string name_;
  OmplConfig config_;
  KinodynamicPlanner planner_;
  PotentialController potential_{PotentialConfig{}, core::Placement::kEdge};  ///< fallback, at the edge too
  std::vector<UavTrack> tracks_;
  std::vector<int> order_;                  ///< planning priority, highest first
  std::vector<MovingSphere> nce_predictions_;
  std::vector<core::Vec3> potential_actions_;
  int episode_replans_ = 0;
  int episode_fallbacks_ = 0;
  Stats stats_;
};

}  // namespace vp::planners
