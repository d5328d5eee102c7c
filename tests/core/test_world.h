#pragma once
// Shared fixtures for core tests: the paper model, and a model whose scenario is edited in code.

#include "core/scenario.h"
#include "core/simulator.h"

#include <functional>

namespace vp::core::testing {

inline Model PaperModel() { return Model::Load("data/scenarios/paper.yaml"); }

/// The paper scenario with `edit` applied to its config.
inline Model EditedModel(const std::function<void(ScenarioConfig*)>& edit) {
  ScenarioConfig config = LoadScenarioConfig("data/scenarios/paper.yaml");
  edit(&config);
  return Model(config, geometry::VertiportStructure::Load(config.vertiport_file));
}

/// A reset episode with every UAV parked far apart at mid height, NCEs out of the way, so a
/// test can place exactly the entities it is about.
inline EpisodeState QuietState(const Model& model) {
  EpisodeState s;
  ResetEpisode(model, 7, 0, &s);
  for (std::size_t i = 0; i < s.uavs.size(); ++i) {
    s.uavs[i].p = Vec3(-4.0 + 1.5 * double(i), 4.0, 3.0);
    s.uavs[i].v.setZero();
    s.uavs[i].mission.destination = s.uavs[i].p + Vec3(0.0, 0.0, 1.0);
  }
  for (std::size_t k = 0; k < s.nces.size(); ++k) {
    s.nces[k].p = Vec3(-4.0 + 2.0 * double(k), -4.5, 4.5);
    s.nces[k].waypoint = s.nces[k].p;  // parked: speed 0 is set by the test if needed
  }
  return s;
}

}  // namespace vp::core::testing
