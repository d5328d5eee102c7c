#pragma once
/// The plain C++ half of the Python module (no pybind11 here): scenario overrides, the padded
/// set-observation layout shared by ParallelEnv and VectorEnv, the environment behind ParallelEnv
/// (EnvCore), the controllers, safety filter and run summary driven from Python, and the batch
/// that VectorEnv steps into caller-owned (numpy) buffers. module.cc
/// only converts between these and Python objects.
///
/// Padded observation of one UAV, float32, D = 9 + 16 K values with K = max_entities
/// ((num_uavs - 1) + num_nces + structure components, unless capped):
///   [0, 9)            ego: destination - p (3), p (3), v (3)              (core::kEgoFeatures)
///   [9, 9 + 15 K)     K entity rows of core::kEntityFeatures, nearest first, zero padded
///   [9 + 15 K, D)     entity mask: 1 for a real row, 0 for padding
/// Entities beyond K (only when max_entities is capped) are dropped, farthest first.

#include "core/controller.h"
#include "core/observation.h"
#include "core/runner.h"
#include "core/scenario.h"
#include "core/simulator.h"
#include "core/vector_env.h"

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace vp::safety {
class SafetyLayer;
}

namespace vp::python {

/// Names accepted as scenario overrides (ScenarioConfig fields, e.g. "num_nces", "nce_speed").
const std::vector<std::string>& OverrideNames();
/// Sets one field; throws io::ConfigError "override '<key>': ..." for an unknown key or a value
/// outside the range the scenario file reader accepts.
void ApplyOverride(core::ScenarioConfig* config, const std::string& key, double value);

struct ObservationLayout {
  int max_entities = 0;  ///< K
  int ego_offset = 0;
  int entities_offset = core::kEgoFeatures;
  int mask_offset = 0;
  int size = 0;          ///< D
};
/// `max_entities` < 0: every entity the scenario can have.
ObservationLayout MakeLayout(const core::Model& model, int max_entities = -1);

/// Writes the padded observation of UAV `uav` into out[0, layout.size). `scratch` is reused.
void WritePaddedObservation(const core::Model& model, const core::EpisodeState& state, int uav,
                            const ObservationLayout& layout, core::Observation* scratch, float* out);

/// What one agent's step reports (PettingZoo's reward, termination, truncation and info).
struct AgentStep {
  int uav = 0;
  double reward = 0.0;
  bool terminated = false;  ///< success or collision
  bool truncated = false;   ///< timeout
  bool limit_exceeded = false;  ///< |a| > a_max was scaled onto the ball
  bool boundary_exit = false;   ///< left the airspace in this step
  bool ended = false;       ///< the mission ended in this step: `outcome` and what follows are set
  std::string outcome;      ///< "success", "collision" or "timeout" (core::ToString)
  bool collided = false;    ///< `collision_with` and `partner` are set
  std::string collision_with;  ///< "uav", "structure" or "nce"
  int partner = -1;
  bool arrived = false;     ///< success: `arrival_time_s` is set
  double arrival_time_s = 0.0;
};

/// One environment, the state behind ParallelEnv: agents "uav_<i>", resets to episode k of a
/// seed, steps from per-agent actions (BeginStep, SetAction for each agent, FinishStep) or from
/// an action row per UAV (StepRows). Bad input throws std::invalid_argument, a step out of order
/// std::logic_error, each message naming the method and the agent.
class EnvCore {
 public:
  using ModelPtr = std::shared_ptr<const core::Model>;
  /// `max_entities` < 0: every entity the scenario can have (MakeLayout).
  EnvCore(ModelPtr model, int max_entities);

  const core::Model& model() const { return *model_; }
  const ModelPtr& model_ptr() const { return model_; }
  const core::EpisodeState& state() const { return state_; }
  const core::StepResult& result() const { return result_; }
  const ObservationLayout& layout() const { return layout_; }
  /// Resets so far: an episode is identified by (env, generation).
  std::int64_t generation() const { return generation_; }
  bool has_reset() const { return generation_ > 0; }
  const std::vector<std::string>& names() const { return names_; }
  int num_uavs() const { return static_cast<int>(names_.size()); }

  /// Episode `episode` (>= 0) of `seed`.
  void Reset(std::uint64_t seed, std::int64_t episode);
  /// The padded observation of UAV `uav` into out[0, layout().size).
  void Observe(int uav, float* out) const;
  /// The UAVs still flying, in index order.
  std::vector<int> ActiveUavs() const;

  /// Throws std::logic_error before a reset and after the episode ended.
  void RequireSteppable() const;
  /// Starts a step from per-agent actions: every action zero, none given yet.
  void BeginStep();
  /// The UAV of agent `name`; throws if it is not an active agent (naming the active ones).
  int ActiveIndex(const std::string& name) const;
  /// The action of an active UAV (ActiveIndex); throws if it is not finite.
  void SetAction(int uav, const core::Vec3& action);
  /// Checks that every active agent has an action, steps, and returns what each agent that was
  /// active at the start of the step reports, in index order.
  std::vector<AgentStep> FinishStep();
  /// A step from one row (x, y, z) per UAV, num_uavs() x 3 doubles; rows of inactive UAVs are
  /// ignored, those of active ones must be finite.
  void StepRows(const double* rows);

 private:
  void CheckFinite(const core::Vec3& a, int uav) const;
  std::string ActiveList() const;

  ModelPtr model_;
  ObservationLayout layout_;
  core::EpisodeState state_;
  core::StepResult result_;
  mutable core::Observation scratch_;
  std::vector<core::Vec3> actions_;
  std::vector<std::uint8_t> given_;
  int num_given_ = 0;
  std::vector<std::string> names_;
  std::unordered_map<std::string, int> index_;
  std::int64_t generation_ = 0;
};

/// Which episode of which EnvCore a stateful controller or filter saw last, so that
/// BeginEpisode runs exactly once per episode.
struct EpisodeTracker {
  const EnvCore* env = nullptr;
  std::int64_t generation = -1;
  bool NewEpisode(const EnvCore& e);
};

/// Throws std::invalid_argument "<who>: made for another environment's scenario; ..." unless
/// `env` flies `model`, std::logic_error before its first reset.
void RequireSameModel(const EnvCore& env, const EnvCore::ModelPtr& model, const char* who);

/// A controller of the registry (controllers/controllers.h) flying an EnvCore, optionally inside
/// the safety layer: Python's Controller.
class ControllerCore {
 public:
  /// `safety`: the spec of `vertiport run --safety` ("none", "ipopt,braking_decel=0.5", ...).
  ControllerCore(const std::string& name, const EnvCore& env, const std::string& safety);
  ~ControllerCore();
  /// The commands for every UAV of `env`'s state (zero for inactive ones); the first call of an
  /// episode begins it for the controller.
  const std::vector<core::Vec3>& Act(const EnvCore& env);
  void EndEpisode(const EnvCore& env);
  /// The controller's stats as summary.json's `controller_stats` (JSON text).
  std::string StatsJson() const;
  std::string name() const;
  std::string placement() const;

 private:
  EnvCore::ModelPtr model_;
  std::unique_ptr<core::Controller> controller_;
  std::vector<core::Vec3> actions_;
  EpisodeTracker tracker_;
};

/// The safety layer over actions proposed from Python: Python's SafetyFilter.
class SafetyFilterCore {
 public:
  /// `safety`: a spec of `vertiport run --safety` other than "none" (io::ConfigError for
  /// "none"). The proposing policy is unknown to the layer: it senses the scenario's
  /// `sensing_range` unless the spec says.
  SafetyFilterCore(const EnvCore& env, const std::string& safety);
  ~SafetyFilterCore();
  /// RequireSameModel for "SafetyFilter.filter".
  void RequireEnv(const EnvCore& env) const;
  /// `proposed` and `safe`: num_uavs x 3 rows; rows of inactive UAVs are copied. `modified[i]`:
  /// the layer changed UAV i's action.
  void Filter(const EnvCore& env, const double* proposed, double* safe, bool* modified);
  /// The layer's stats (`safety_stats`, JSON text).
  std::string StatsJson() const;
  int num_uavs() const;

 private:
  EnvCore::ModelPtr model_;
  std::unique_ptr<safety::SafetyLayer> layer_;
  EpisodeTracker tracker_;
};

/// Mission records of finished episodes, summarised by the same code as `vertiport run`
/// (core/run_directory.h): Python's RunAccumulator.
class RunAccumulatorCore {
 public:
  /// Throws std::logic_error if `env`'s episode has not ended.
  void AddEpisode(const EnvCore& env);
  void AddLimitSteps(std::int64_t n) { run_.limit_exceeded_steps += n; }
  void SetWallTime(double s) { run_.wall_time_s = s; }
  /// summary.json's metrics (JSON text).
  std::string SummaryJson() const;
  const std::vector<core::MissionRecord>& missions() const { return run_.missions; }

 private:
  core::RunResult run_;
  EnvCore::ModelPtr model_;
};

/// Bits of the per-step event flags.
enum EventBits : std::uint8_t { kEventSuccess = 1, kEventCollision = 2, kEventBoundaryExit = 4 };

/// Caller-owned, row-major output buffers of a batch of n environments with U UAVs each.
struct BatchBuffers {
  double* actions = nullptr;        ///< n x U x 3, input, m/s^2
  float* observations = nullptr;    ///< n x U x D
  std::uint8_t* agent_mask = nullptr;  ///< n x U: UAV active (observation valid) now
  double* rewards = nullptr;        ///< n x U, reward of the last step
  std::uint8_t* terminated = nullptr;  ///< n x U: mission ended this step (success, collision)
  std::uint8_t* truncated = nullptr;   ///< n x U: still flying at the horizon (timeout)
  std::uint8_t* events = nullptr;      ///< n x U: EventBits of the last step
  std::int8_t* collision_kind = nullptr;  ///< n x U: core::CollisionKind of a collision this step
  std::uint8_t* done = nullptr;     ///< n: the episode ended this step (and was reset)
  std::int64_t* episode = nullptr;  ///< n: episode index now being played
  std::int32_t* t = nullptr;        ///< n: steps taken in the current episode
};

/// core::VectorEnv plus the padded outputs. Environment e plays episodes e, e + n, ... of the
/// seed; one that finished is reset at once, so observations after a done are the new
/// episode's first ones while rewards/terminated/truncated/events belong to the finished one.
class Batch {
 public:
  Batch(const core::Model& model, std::uint64_t seed, int num_envs, const ObservationLayout& layout,
        const BatchBuffers& buffers);
  /// Restarts every environment at episodes 0..n-1 of `seed`; clears the step outputs.
  void Reset(std::uint64_t seed);
  /// Throws std::invalid_argument naming env and UAV if an active UAV's action is not finite;
  /// nothing is stepped then.
  void CheckActions() const;
  /// Reads buffers.actions, steps every environment, writes every output. Returns env steps.
  int Step();
  int size() const { return num_envs_; }
  const core::VectorEnv& env() const { return *env_; }
  std::int64_t agent_steps() const { return agent_steps_; }

 private:
  void WriteObservations();

  const core::Model* model_;
  ObservationLayout layout_;
  BatchBuffers buf_;
  int num_envs_;
  std::unique_ptr<core::VectorEnv> env_;
  core::Observation scratch_;
  std::int64_t agent_steps_ = 0;
};

}  // namespace vp::python
