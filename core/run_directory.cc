#include "core/run_directory.h"

#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/format.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vp::core {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Outcome(const MissionRecord& m) {
  if (m.outcome == UavStatus::kCollided) return std::string("collision:") + ToString(m.collision);
  return ToString(m.outcome);
}

std::string Partner(const Model& model, const MissionRecord& m) {
  if (m.outcome != UavStatus::kCollided) return "";
  if (m.collision == CollisionKind::kStructure) return model.structure().components()[m.partner].name;
  return std::string(m.collision == CollisionKind::kUav ? "uav" : "nce") + std::to_string(m.partner);
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

// --- summary.json ------------------------------------------------------------------------------

void WriteSummaryMetrics(const SummaryAccumulator& missions, const RunResult& run, const Model* model,
                         json* out) {
  WriteSummaryJson(missions.Summary(), run, out);
  if (!model) return;
  WriteStructureBreakdown(*model, missions, &(*out)["structure_collisions_by_component"]);
  WritePadBreakdown(*model, missions, &(*out)["missions_by_pad"]);
}

void WriteSummaryMetrics(const RunResult& run, const Model* model, json* out) {
  SummaryAccumulator missions;
  for (const MissionRecord& m : run.missions) missions.AddMission(m);
  for (double r : run.episode_rewards) missions.AddEpisodeReward(r);
  WriteSummaryMetrics(missions, run, model, out);
}

json RunSummaryJson(const Model& model, const Controller& controller, const RunSettings& settings,
                    const SummaryAccumulator& missions, const RunResult& run) {
  json j;
  j["controller"] = controller.name();
  j["safety"] = settings.safety;
  j["safety_params"] = settings.safety_params;
  j["information"] = controller.Information(model);
  j["scenario"] = model.config().name;
  j["scenario_file"] = settings.scenario_file;
  j["scenario_params"] = ScenarioParamsJson(model.config());
  j["sensing_range_m"] = settings.sensing_range_m;
  j["seed"] = settings.seed;
  j["episodes"] = settings.episodes;
  // The scenario's edge link and where the controller runs, i.e. what the link delays for it.
  const LinkConfig& link = model.config().link;
  j["link"] = {{"latency_ms", link.latency_ms},
               {"jitter_ms", link.jitter_ms},
               {"loss", link.loss},
               {"placement", ToString(controller.placement())}};
  WriteSummaryMetrics(missions, run, &model, &j);
  json stats = json::object();
  controller.WriteStats(&stats);
  if (stats.contains("safety_stats")) {
    j["safety_stats"] = stats["safety_stats"];
    stats.erase("safety_stats");
  }
  j["controller_stats"] = stats;
  return j;
}

int CheckSchemaVersion(const std::string& file, const json* value, int newest) {
  if (value == nullptr) return 1;
  if (value->is_number_integer()) {
    const auto v = value->get<std::int64_t>();
    if (v >= 1 && v <= newest) return static_cast<int>(v);
  }
  throw io::ConfigError(file + ": schema_version: value " + value->dump() +
                        " is not supported (this build reads 1-" + std::to_string(newest) + ")");
}

void WriteSummaryFile(const std::string& dir, const json& summary) {
  json file = summary;
  file["schema_version"] = kSummarySchemaVersion;
  io::WriteFileAtomically(dir + "/" + kSummaryFile, file.dump(2) + "\n");
}

json ReadSummaryFile(const std::string& dir) {
  const std::string path = dir + "/" + kSummaryFile;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::ConfigError(path + ": cannot open (not a `vertiport run` output directory?)");
  std::ostringstream text;
  text << in.rdbuf();
  json summary;
  try {
    summary = json::parse(text.str());
  } catch (const json::exception& e) {
    throw io::ConfigError(path + ": malformed JSON (" + e.what() + ")");
  }
  const bool versioned = summary.is_object() && summary.contains("schema_version");
  CheckSchemaVersion(path, versioned ? &summary["schema_version"] : nullptr, kSummarySchemaVersion);
  return summary;
}

// --- episodes.csv ------------------------------------------------------------------------------

const std::string& EpisodesCsvHeader() {
  static const std::string header =
      "episode,uav,mission,outcome,collision_partner,arrival_time_s,boundary_exits,min_clearance_m,reward";
  return header;
}

EpisodeRow ToEpisodeRow(const Model& model, const MissionRecord& m) {
  EpisodeRow row;
  row.episode = m.episode;
  row.uav = m.uav;
  row.mission = ToString(m.type);
  row.outcome = Outcome(m);
  row.collision_partner = Partner(model, m);
  if (m.arrival_time_s >= 0) row.arrival_time_s = m.arrival_time_s;
  row.boundary_exits = m.boundary_exits;
  row.min_clearance_m = m.min_clearance_m;
  row.reward = m.reward;
  return row;
}

std::string FormatEpisodeRow(const EpisodeRow& r) {
  std::string out = std::to_string(r.episode) + ',' + std::to_string(r.uav) + ',' + r.mission + ',' +
                    r.outcome + ',' + r.collision_partner + ',';
  if (r.arrival_time_s) out += io::Format("%.1f", *r.arrival_time_s);
  out += io::Format(",%d,%.6f,%.1f\n", r.boundary_exits, r.min_clearance_m, r.reward);
  return out;
}

EpisodesCsvWriter::EpisodesCsvWriter(const std::string& dir, const Model& model)
    : file_(std::make_unique<io::AtomicFile>(dir + "/" + kEpisodesFile)), model_(model) {
  file_->stream() << EpisodesCsvHeader() << '\n';
}

EpisodesCsvWriter::~EpisodesCsvWriter() = default;

void EpisodesCsvWriter::Write(const MissionRecord& m) { file_->stream() << FormatEpisodeRow(ToEpisodeRow(model_, m)); }

void EpisodesCsvWriter::Commit() { file_->Commit(); }

std::vector<EpisodeRow> ReadEpisodesCsv(const std::string& dir) {
  const std::string path = dir + "/" + kEpisodesFile;
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path + ": cannot open (a `vertiport run` directory has episodes.csv)");
  std::string line;
  std::getline(in, line);
  const std::string& expected = EpisodesCsvHeader();
  if (line != expected) throw io::ConfigError(path + ": line 1: header is not `" + expected + "`");
  std::vector<EpisodeRow> rows;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::vector<std::string> c = SplitCsvLine(line);
    if (c.size() != 9) {
      throw io::ConfigError(path + ": line " + std::to_string(number) + ": expected 9 fields, got " +
                            std::to_string(c.size()));
    }
    try {
      EpisodeRow r;
      r.episode = std::stoll(c[0]);
      r.uav = std::stoi(c[1]);
      r.mission = c[2];
      r.outcome = c[3];
      r.collision_partner = c[4];
      if (!c[5].empty()) r.arrival_time_s = std::stod(c[5]);
      r.boundary_exits = std::stoi(c[6]);
      r.min_clearance_m = std::stod(c[7]);
      r.reward = std::stod(c[8]);
      rows.push_back(std::move(r));
    } catch (const std::exception&) {
      throw io::ConfigError(path + ": line " + std::to_string(number) + ": not a number where one is expected");
    }
  }
  return rows;
}

// --- trajectories/ -----------------------------------------------------------------------------

std::string TrajectoriesDir(const std::string& dir) { return dir + "/" + kTrajectoriesDir; }

std::string TrajectoryFileName(std::int64_t episode) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "episode_%04lld.jsonl", static_cast<long long>(episode));
  return buf;
}

std::map<long long, std::string> RecordedEpisodes(const std::string& dir) {
  std::map<long long, std::string> files;
  const fs::path traj = fs::path(dir) / kTrajectoriesDir;
  std::error_code ec;
  if (!fs::is_directory(traj, ec)) return files;
  for (const auto& entry : fs::directory_iterator(traj, ec)) {
    const std::string name = entry.path().filename().string();
    long long episode = 0;
    char tail[8] = {0};
    if (std::sscanf(name.c_str(), "episode_%lld.jsonl%7s", &episode, tail) == 1 &&
        name.size() > 6 && name.compare(name.size() - 6, 6, ".jsonl") == 0) {
      files[episode] = entry.path().string();
    }
  }
  return files;
}

void ReadTrajectoryFile(const std::string& path, const std::function<void(const json& header)>& on_header,
                        const std::function<void(const json& record, const std::string& where)>& on_record) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path + ": cannot open");
  std::string line;
  int number = 0;
  bool have_header = false;
  long long records = 0;
  // The first record whose t is not its index, reported once every record has been read.
  std::optional<std::pair<long long, long long>> out_of_order;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::string where = path + ": line " + std::to_string(number);
    json r;
    try {
      r = json::parse(line);
    } catch (const json::exception& e) {
      throw io::ConfigError(where + ": malformed JSON (" + e.what() + ")");
    }
    try {
      if (!have_header) {
        if (!r.value("header", false)) throw io::ConfigError(where + ": header: first record is not a header");
        for (const char* key : {"components", "missions", "dt", "uav_radius", "nce_radius", "airspace"}) {
          if (!r.contains(key)) throw io::ConfigError(where + ": " + key + ": missing in the header");
        }
        have_header = true;
        on_header(r);
        continue;
      }
      on_record(r, where);
      const long long t = r.at("t").get<long long>();
      if (t != records && !out_of_order) out_of_order.emplace(records, t);
      ++records;
    } catch (const json::exception& e) {
      throw io::ConfigError(where + ": unexpected record (" + e.what() + ")");
    }
  }
  if (!have_header) throw io::ConfigError(path + ": header: empty file");
  if (records == 0) throw io::ConfigError(path + ": no state records after the header");
  if (out_of_order) {
    throw io::ConfigError(path + ": t: records are not t = 0, 1, 2, ... (record " +
                          std::to_string(out_of_order->first) + " has t = " + std::to_string(out_of_order->second) +
                          ")");
  }
}

}  // namespace vp::core
