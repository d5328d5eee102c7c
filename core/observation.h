#pragma once
/// The observation every learned policy sees (SPEC section 4), built once here for all
/// controllers: per active UAV an ego vector and the variable-size set of entities within
/// sensing range, packed flat (CSR) so a batch goes to LibTorch without copies.

#include "core/state.h"
#include "core/world_view.h"

#include <cstdint>
#include <vector>

namespace vp::core {

/// Ego features: [destination - p (3), p (3), v (3)], m and m/s, world frame.
constexpr int kEgoFeatures = 9;

/// Entity features, world frame, relative to the observing UAV i:
///   [0..2]  type one-hot (UAV, NCE, structure)
///   [3..5]  relative position of the entity's centre, p_k - p_i, m
///   [6..8]  relative velocity, v_k - v_i, m/s (structure: -v_i)
///   [9]     radius, m
///   [10..12] axis (unit; zero for spheres)
///   [13]    half length, m (zero for spheres)
///   [14]    surface distance between the UAV sphere and the entity, m (negative = overlap)
constexpr int kEntityFeatures = 15;

struct ObservationOptions {
  /// Entities farther than this surface distance are not observed, m. Default: scenario's.
  double sensing_range = -1.0;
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
