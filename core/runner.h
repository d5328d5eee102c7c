#pragma once
/// Flies a controller through N seeded episodes and collects per-mission records. The same
/// (seed, episode) gives the same initial conditions and NCE paths for every controller, so two
/// runs with the same seed are a paired comparison.

#include "core/controller.h"
#include "core/simulator.h"

#include <functional>
#include <string>
#include <vector>

namespace vp::core {

/// One UAV mission's outcome (a row of episodes.csv).
struct MissionRecord {
  std::int64_t episode = 0;
  int uav = 0;
  MissionType type = MissionType::kLanding;
  UavStatus outcome = UavStatus::kTimeout;
  CollisionKind collision = CollisionKind::kNone;
  int partner = -1;            ///< UAV id, NCE id or component index
  int pad = -1;                ///< the mission's pad (Mission::pad): its end pad or start pad
  double arrival_time_s = -1;  ///< successful missions only, else -1
  int boundary_exits = 0;
  double min_clearance_m = 0;  ///< min surface distance to anything over the mission
  double reward = 0;           ///< sum of the UAV's step rewards
};

/// Receives every step of an episode (trajectory recording, demonstrations).
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void BeginEpisode(const Model& model, const EpisodeState& state) {}
  /// `before` is the state at time t, `actions` what the controller commanded (for an edge
  /// controller over a real link: what it sent, not what reached the UAVs), `result` what
  /// was applied and what happened; `after` is the state at t + 1.
  virtual void OnStep(const Model& model, const EpisodeState& before,
                      const std::vector<Vec3>& actions, const StepResult& result,
                      const EpisodeState& after) {}
  virtual void EndEpisode(const Model& model, const EpisodeState& state) {}
};

/// A finished episode's mission records (one per UAV) and its reward summed over the UAVs.
using EpisodeFn = std::function<void(const std::vector<MissionRecord>& missions, double reward)>;

struct RunOptions {
  std::int64_t episodes = 100;
  std::uint64_t seed = 1;
  std::int64_t first_episode = 0;
  /// Called after each episode, in order (streaming outputs such as episodes.csv).
  EpisodeFn on_episode;
  /// false: RunResult::missions and episode_rewards stay empty, so memory does not grow with
  /// the number of episodes (use on_episode and a SummaryAccumulator instead).
  bool keep_missions = true;
};

struct RunResult {
  std::vector<MissionRecord> missions;  ///< empty unless RunOptions::keep_missions
  std::vector<double> episode_rewards;  ///< sum over the UAVs of an episode (same)
  std::int64_t env_steps = 0;
  double wall_time_s = 0.0;     ///< whole loop: controller, observation, simulator
  double sim_time_s = 0.0;      ///< Step() only
  double controller_time_s = 0.0;
  std::int64_t non_finite_actions = 0;
  std::int64_t limit_exceeded_steps = 0;
};

using ProgressFn = std::function<void(std::int64_t episodes_done, std::int64_t total)>;

/// Runs episodes [first_episode, first_episode + episodes) of `seed`. With the scenario's edge
/// link, an edge controller's commands reach the UAVs through EdgeLink::DeliverCommands.
RunResult RunEpisodes(const Model& model, Controller* controller, const RunOptions& options,
                      StepObserver* observer = nullptr, const ProgressFn& progress = {});

/// Per-mission records of a finished episode.
void AppendMissionRecords(const Model& model, const EpisodeState& state,
                          std::vector<MissionRecord>* out);

}  // namespace vp::core
