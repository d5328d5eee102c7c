#pragma once
/// Expert demonstrations for behaviour cloning: for every step of every successful mission,
/// the observation exactly as the learned policies see it (core/observation.h) and the
/// acceleration the simulator applied.
///
/// File format (little-endian, version 1):
///   header:  char magic[8] = "VPDEMO1\0"; u32 version = 1; u32 ego_features (= kEgoFeatures);
///            u32 entity_features (= kEntityFeatures); u32 reserved = 0; u64 record_count
///   record:  i64 episode; i32 uav; i32 step (time index t of the observation);
///            u8 mission (0 landing, 1 takeoff); u8 outcome (always 1 = success today);
///            u16 entity_count; f32 ego[ego_features]; f32 entities[entity_count][entity_features]
///            (nearest first); f32 action[3] (applied acceleration, m/s^2, world frame)
/// Files are written to a temporary and renamed, so a file that exists is complete.

#include "core/observation.h"
#include "core/runner.h"

#include <cstdint>
#include <string>
#include <vector>

namespace vp::core {

struct DemoRecord {
  std::int64_t episode = 0;
  int uav = 0;
  int step = 0;
  MissionType mission = MissionType::kLanding;
  std::uint8_t outcome = 1;
};

/// In-memory demonstrations: one observation agent row per record.
struct Demonstrations {
  std::vector<DemoRecord> records;
  Observation obs;             ///< agent row k belongs to records[k]
  std::vector<float> actions;  ///< 3 per record
  std::size_t size() const { return records.size(); }
};

/// A StepObserver that keeps the steps of successful missions (see RunEpisodes).
class DemonstrationRecorder : public StepObserver {
 public:
  void BeginEpisode(const Model& model, const EpisodeState& state) override;
  void OnStep(const Model& model, const EpisodeState& before, const std::vector<Vec3>& actions,
              const StepResult& result, const EpisodeState& after) override;
  void EndEpisode(const Model& model, const EpisodeState& state) override;

  const Demonstrations& demonstrations() const { return kept_; }
  std::int64_t missions_seen() const { return missions_seen_; }
  std::int64_t missions_kept() const { return missions_kept_; }

 private:
  Demonstrations episode_;  // the current episode, all UAVs
  Demonstrations kept_;
  std::int64_t missions_seen_ = 0, missions_kept_ = 0;
};

/// Writes atomically; throws std::runtime_error naming the path on failure.
void WriteDemonstrations(const std::string& path, const Demonstrations& demos);
/// Reads and validates; throws io::ConfigError naming the file and byte offset on corruption.
Demonstrations ReadDemonstrations(const std::string& path);

/// Appends agent row `agent` of `src` to `dst` (the same entities, in order).
void AppendObservationRow(const Observation& src, int agent, Observation* dst);

}  // namespace vp::core
