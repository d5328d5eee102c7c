#pragma once
/// The observation every learned policy sees (SPEC section 4), built once here for all
/// controllers: per active UAV an ego vector and the variable-size set of entities within
/// sensing range, packed flat (CSR) so a batch goes to LibTorch without copies.

#include "core/state.h"
#include "core/world_view.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace vp::core {

/// Ego features: [destination - p (3), p (3), v (3)], m and m/s, world frame.
constexpr int kEgoFeatures = 9;

/// Entity features, world frame, relative to the observing UAV i, by index into an entity row
/// (Observation::entity). Written by AppendAgentObservation; every reader names them.
namespace entity_feature {
constexpr int kTypeOneHot = 0;          ///< [0..2] type one-hot, index EntityType (UAV, NCE, structure)
constexpr int kRelativePosition = 3;    ///< [3..5] p_k - p_i of the entity's centre, m
constexpr int kRelativeVelocity = 6;    ///< [6..8] v_k - v_i, m/s (structure: -v_i)
constexpr int kRadius = 9;              ///< radius, m
constexpr int kAxis = 10;               ///< [10..12] unit axis (zero for spheres)
constexpr int kHalfLength = 13;         ///< half length, m (zero for spheres)
/// Surface distance between the UAV sphere and the entity, m (negative = overlap); an entity
/// is observed iff this is <= the sensing range (InSensingRange).
constexpr int kSurfaceDistance = 14;
}  // namespace entity_feature
constexpr int kEntityFeatures = entity_feature::kSurfaceDistance + 1;

/// The one rule of what is observed: an entity whose surface distance to the UAV sphere is
/// within the range, m. Used when observations are built and when recorded demonstrations are
/// cut down to a policy's range (learning::LoadDemoSet). (A NaN distance counts as within, as
/// it always has; observations never hold one and demonstration files reject them.)
inline bool InSensingRange(double surface_distance, double range) {
  return !(surface_distance > range);
}

/// Which range an observation is built with. The scenario's `sensing_range` is the range of
/// every consumer without one of its own; a learned policy passes the range it was trained
/// with (stored in its file, Controller::SensingRange), which wins over the scenario's: the
/// network has only seen entity sets cut at that range. `vertiport run` states the range each
/// controller used in summary.json (`sensing_range_m`).
struct ObservationOptions {
  /// Entities farther than this surface distance are not observed, m, > 0; empty: the
  /// scenario's `sensing_range`.
  std::optional<double> sensing_range;

  /// The range these options give with `config`, m.
  double RangeFor(const ScenarioConfig& config) const {
    return sensing_range ? *sensing_range : config.sensing_range;
  }
};

struct Observation {
  int num_agents = 0;
  std::vector<int> agent_uav;      ///< UAV index of each agent row (active UAVs only)
  std::vector<float> ego;          ///< num_agents x kEgoFeatures
  std::vector<int> entity_offset;  ///< num_agents + 1; entities of agent a: [off[a], off[a+1])
  std::vector<float> entities;     ///< total x kEntityFeatures, nearest first within an agent

  int num_entities(int agent) const { return entity_offset[agent + 1] - entity_offset[agent]; }
  const float* ego_of(int agent) const { return ego.data() + agent * kEgoFeatures; }
  const float* entity(int agent, int k) const {
    return entities.data() + (entity_offset[agent] + k) * kEntityFeatures;
  }
  void Clear() {
    num_agents = 0;
    agent_uav.clear();
    ego.clear();
    entity_offset.assign(1, 0);
    entities.clear();
  }
};

/// The observation is an onboard view: the UAV's own state fresh, every other UAV and NCE as
/// it last heard of them over the edge link (WorldView::UpdateAsSeenBy; with an ideal link the
/// current state).

/// Builds the observation of every active UAV of `state` into `out` (buffers are reused).
void BuildObservation(const Model& model, const EpisodeState& state, Observation* out,
                      const ObservationOptions& options = {});

/// Observation of one UAV appended to `out` as one more agent (for demos and tests).
void AppendAgentObservation(const Model& model, const EpisodeState& state, int uav,
                            Observation* out, const ObservationOptions& options = {});
/// The same from a world view already updated to `state`: UpdateAsSeenBy(state, uav) for the
/// onboard view, Update(state) for the current one.
void AppendAgentObservation(const WorldView& world, const EpisodeState& state, int uav,
                            Observation* out, const ObservationOptions& options = {});

}  // namespace vp::core
