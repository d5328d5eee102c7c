#pragma once
/// The 10 Hz simulator: reset an episode from (seed, episode index), step it with one
/// acceleration command per UAV. Free functions over (const Model&, EpisodeState*), so a
/// planner, a policy and a batch of environments share one model without copies.

#include "core/state.h"

#include <vector>

namespace vp::core {

/// One step of the paper's discrete kinematics with the limits enforced:
/// |a| is clipped to a_max, then |v + dt a| to v_max (the applied a is adjusted so that
/// v_next = v + dt a and p_next = p + dt (v + v_next) / 2 hold exactly for the applied a).
/// This is the only integrator: the simulator and the OMPL propagator both call it.
struct KinematicStep {
  Vec3 p_next = Vec3::Zero();
  Vec3 v_next = Vec3::Zero();
  Vec3 a_applied = Vec3::Zero();
  bool limit_exceeded = false;  ///< commanded |a| > a_max or the resulting |v| > v_max
};
KinematicStep IntegrateUav(const ScenarioConfig& config, const Vec3& p, const Vec3& v,
                           const Vec3& a_command);

enum class EventType : std::uint8_t { kSuccess, kCollision, kBoundary };
const char* ToString(EventType type);

struct StepEvent {
  EventType type = EventType::kSuccess;
  int uav = -1;
  CollisionKind with_kind = CollisionKind::kNone;  ///< for collisions
  int with = -1;  ///< other UAV, NCE or component index (collisions)
};

/// Outputs of one step; sized once per model and reused (no allocation in steady state).
struct StepResult {
  std::vector<double> rewards;         ///< per UAV, 0 for UAVs inactive before the step
  std::vector<Vec3> applied;           ///< applied acceleration per UAV (zero if inactive)
  std::vector<std::uint8_t> limit_exceeded;
  std::vector<std::uint8_t> was_active;  ///< active at the start of this step
  std::vector<StepEvent> events;
  bool done = false;
};

/// Seeds, assigns missions and places NCEs. Episode i of seed S is the same whoever flies it.
void ResetEpisode(const Model& model, std::uint64_t seed, std::int64_t episode,
                  EpisodeState* state);

/// Advances the state by one step. `actions` holds one command per UAV (entries of inactive
/// UAVs are ignored). Non-finite commands are counted and replaced by zero acceleration.
void Step(const Model& model, const std::vector<Vec3>& actions, EpisodeState* state,
          StepResult* result);

/// Seed of the mission stream and of the NCE stream of an episode.
std::uint64_t EpisodeStreamSeed(std::uint64_t seed, std::int64_t episode, int stream);

}  // namespace vp::core
