#pragma once
/// The plain C++ half of the Python module (no pybind11 here): scenario overrides, the padded
/// set-observation layout shared by ParallelEnv and VectorEnv, and the batch that VectorEnv
/// steps into caller-owned (numpy) buffers.
///
/// Padded observation of one UAV, float32, D = 9 + 16 K values with K = max_entities
/// ((num_uavs - 1) + num_nces + structure components, unless capped):
///   [0, 9)            ego: destination - p (3), p (3), v (3)              (core::kEgoFeatures)
///   [9, 9 + 15 K)     K entity rows of core::kEntityFeatures, nearest first, zero padded
///   [9 + 15 K, D)     entity mask: 1 for a real row, 0 for padding
/// Entities beyond K (only when max_entities is capped) are dropped, farthest first.

#include "core/observation.h"
#include "core/scenario.h"
#include "core/vector_env.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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
