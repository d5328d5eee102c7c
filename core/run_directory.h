#pragma once
/// The output directory of `vertiport run` (SPEC section 7), written and read here only:
///
///   summary.json    one JSON object: how the run was made (controller, safety, scenario, seed,
///                   link) and its outcome metrics (rates with 95 % intervals, arrival times,
///                   per-component and per-pad breakdowns, timing)
///   episodes.csv    one row per UAV mission, in episode order (EpisodesCsvHeader())
///   trajectories/   with `run --record`: episode_NNNN.jsonl per episode (TrajectoryRecorder)
///
/// `vertiport run` writes them, `report` and `view` read them; the metrics part of summary.json
/// is also what bench's cells.json holds per cell and the Python module's RunAccumulator
/// returns (WriteSummaryMetrics). Every reader throws io::ConfigError naming the file.

#include "core/controller.h"
#include "core/metrics.h"
#include "core/runner.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vp::io {
class AtomicFile;
}

namespace vp::core {

inline constexpr char kSummaryFile[] = "summary.json";
inline constexpr char kEpisodesFile[] = "episodes.csv";
inline constexpr char kTrajectoriesDir[] = "trajectories";

// --- summary.json ------------------------------------------------------------------------------

/// The version of summary.json this build writes ("schema_version"; a file without the field
/// is version 1). Readers accept versions 1 to this one and refuse others.
inline constexpr int kSummarySchemaVersion = 2;

/// The schema version of a file from its "schema_version" value (`value` null or absent: the
/// field is missing, version 1). Throws io::ConfigError "<file>: schema_version: value <v> is
/// not supported (this build reads 1-<newest>)" for anything but an integer in [1, newest].
int CheckSchemaVersion(const std::string& file, const nlohmann::json* value, int newest);

/// How a run was made, beyond what the model and the controller say themselves. The safety
/// parts come from safety/ (which sits above core): the caller fills them.
struct RunSettings {
  std::string scenario_file;  ///< as given on the command line
  std::string safety = "none";  ///< the --safety spec as given
  nlohmann::json safety_params;  ///< the layer's parameters, null without a layer
  nlohmann::json sensing_range_m;  ///< {"scenario", "controller"[, "safety_layer"]}
  std::uint64_t seed = 0;
  std::int64_t episodes = 0;
};

/// The outcome metrics of summary.json: the keys of WriteSummaryJson (core/metrics.h) and,
/// given a model, "structure_collisions_by_component" and "missions_by_pad".
void WriteSummaryMetrics(const SummaryAccumulator& missions, const RunResult& run, const Model* model,
                         nlohmann::json* out);
/// The same from the mission records and episode rewards kept in `run`.
void WriteSummaryMetrics(const RunResult& run, const Model* model, nlohmann::json* out);

/// The whole summary.json object of a run of `controller` (after the run: its stats are read).
nlohmann::json RunSummaryJson(const Model& model, const Controller& controller, const RunSettings& settings,
                              const SummaryAccumulator& missions, const RunResult& run);

/// Writes `summary` with "schema_version": kSummarySchemaVersion as dir/summary.json (indented
/// by 2, atomically).
void WriteSummaryFile(const std::string& dir, const nlohmann::json& summary);
/// dir/summary.json of version 1 or 2 (version 2 only adds the field itself); throws io::ConfigError "<dir>/summary.json: cannot open (...)",
/// "...: malformed JSON (...)" or the refusal of CheckSchemaVersion.
nlohmann::json ReadSummaryFile(const std::string& dir);

// --- episodes.csv ------------------------------------------------------------------------------

/// The header line of episodes.csv (without the newline).
const std::string& EpisodesCsvHeader();

/// One row of episodes.csv as text columns and numbers.
struct EpisodeRow {
  std::int64_t episode = 0;
  int uav = 0;
  std::string mission;           ///< "landing" | "takeoff"
  std::string outcome;           ///< "success", "timeout" or "collision:<uav|structure|nce>"
  std::string collision_partner;  ///< component name, "uav<i>" or "nce<k>"; "" unless collided
  std::optional<double> arrival_time_s;  ///< successful missions only
  int boundary_exits = 0;
  double min_clearance_m = 0.0;
  double reward = 0.0;
};
EpisodeRow ToEpisodeRow(const Model& model, const MissionRecord& m);
/// The row as written, with its newline (arrival and reward to 0.1, clearance to 1e-6).
std::string FormatEpisodeRow(const EpisodeRow& row);

/// dir/episodes.csv, one row per mission, written as episodes finish; Commit() renames it into
/// place.
class EpisodesCsvWriter {
 public:
  EpisodesCsvWriter(const std::string& dir, const Model& model);
  ~EpisodesCsvWriter();
  void Write(const MissionRecord& m);
  void Commit();

 private:
  std::unique_ptr<io::AtomicFile> file_;
  const Model& model_;
};

/// dir/episodes.csv; throws io::ConfigError "<file>: line <n>: ..." for a header other than
/// EpisodesCsvHeader(), a row without 9 fields or a number that is not one.
std::vector<EpisodeRow> ReadEpisodesCsv(const std::string& dir);

// --- trajectories/ -----------------------------------------------------------------------------

/// dir/trajectories
std::string TrajectoriesDir(const std::string& dir);
/// "episode_0042.jsonl"
std::string TrajectoryFileName(std::int64_t episode);
/// The recorded episodes of a run directory: episode index -> file path (none without
/// trajectories/).
std::map<long long, std::string> RecordedEpisodes(const std::string& dir);

/// Reads one trajectory JSONL file (SPEC section 7, TrajectoryRecorder): `on_header` gets the
/// header record (checked to be one, with components, missions, dt, uav_radius, nce_radius and
/// airspace), `on_record` every state record in order with "<file>: line <n>" for its messages.
/// A JSON error in a callback (a missing or mistyped field) is reported as "<where>: unexpected
/// record (...)". Throws io::ConfigError for a file that cannot be opened, malformed JSON, an
/// empty file, no state record, or records whose t are not 0, 1, 2, ...
void ReadTrajectoryFile(const std::string& path, const std::function<void(const nlohmann::json& header)>& on_header,
                        const std::function<void(const nlohmann::json& record, const std::string& where)>& on_record);

}  // namespace vp::core
