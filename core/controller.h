#pragma once
/// The one interface through which every controller flies the simulator: reactive baselines,
/// OMPL planners, learned policies, and the safety layer (a Controller wrapping a Controller).
///
/// Per step the runner calls Act() once for all UAVs of an episode: classical controllers read
/// the full state through the model (centralised knowledge), learned ones read the observation
/// that core/ built (decentralised, SPEC section 4). A controller that plans at the start of an
/// episode does so in BeginEpisode().
///
/// Where a controller runs (placement()) decides what the scenario's edge link does to it
/// (core/link.h). An onboard controller reads its own UAV from `state` and every other entity
/// only through WorldView::UpdateAsSeenBy or AppendAgentObservation (what that UAV last heard);
/// its commands apply at once. An edge controller reads the state as it is; its commands reach
/// the UAVs through the link (the runner sends them).

#include "core/link.h"
#include "core/observation.h"
#include "core/state.h"

#include <nlohmann/json_fwd.hpp>

#include <memory>
#include <string>
#include <vector>

namespace vp::core {

class Controller {
 public:
  virtual ~Controller() = default;

  /// The name as given on the command line, e.g. "potential" or "ompl:SST".
  virtual std::string name() const = 0;

  /// Start of an episode: the state after ResetEpisode.
  virtual void BeginEpisode(const Model& model, const EpisodeState& state) {}

  /// Writes one commanded acceleration (m/s^2, world frame) per UAV into `actions`
  /// (size = number of UAVs; entries of inactive UAVs are ignored). `observation` is null (learned
  /// controllers build their own). Must not throw for numerical trouble: NaN/Inf commands are
  /// counted by the simulator and replaced by hovering.
  virtual void Act(const Model& model, const EpisodeState& state, const Observation* observation,
                   std::vector<Vec3>* actions) = 0;

  /// After the last step of an episode.
  virtual void EndEpisode(const Model& model, const EpisodeState& state) {}

  /// Adds the controller's own figures (planning times, solver counts, ...) to summary.json.
  virtual void WriteStats(nlohmann::json* stats) const {}

  /// Adds what the controller wants recorded about UAV `uav` in the step its last Act()
  /// commanded to that UAV's trajectory record (`record` is the object holding "a_cmd"; the
  /// recorder calls this only for UAVs that were active). Default: adds nothing, so recordings
  /// of controllers that do not override it keep their exact format.
  virtual void DescribeLastStep(int uav, nlohmann::json* record) const {}

  /// Surface distance within which this controller perceives other entities, m (infinity:
  /// the whole airspace). A wrapper such as the safety layer sees no farther by default.
  /// Default: the scenario's `sensing_range`; learned policies return their own.
  virtual double SensingRange(const Model& model) const { return model.config().sensing_range; }

  /// Where the controller runs (see the file comment). Default: the edge, since a controller
  /// that reads other UAVs from `state` has the edge's knowledge. A wrapper runs where it says.
  virtual Placement placement() const { return Placement::kEdge; }

  /// What the controller knows, for reports: e.g. "local sensing 1.5 m", "full state".
  virtual std::string Information(const Model& model) const { return "full state"; }
};

}  // namespace vp::core
