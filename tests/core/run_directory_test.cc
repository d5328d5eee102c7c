// The run directory's files (core/run_directory.h): what the writers write the readers read back,
// and the readers refuse files that are not what a run writes.
#include "core/run_directory.h"

#include "base/config_reader.h"
#include "core/runner.h"
#include "core/trajectory_recorder.h"
#include "planners/reactive.h"
#include "test_world.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vp::core {
namespace {

using testing::ScopedTempDir;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// The ConfigError message of `f`, "" if it does not throw one.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

// Episodes of the potential field on the paper scenario, recorded into `dir` as `run` does.
RunResult FlyAndRecord(const Model& model, const std::string& dir, std::int64_t episodes) {
  std::filesystem::create_directories(TrajectoriesDir(dir));
  planners::PotentialController controller;
  TrajectoryRecorder recorder(TrajectoriesDir(dir), "paper", controller.name());
  EpisodesCsvWriter csv(dir, model);
  RunOptions options;
  options.episodes = episodes;
  options.seed = 5;
  options.on_episode = [&](const std::vector<MissionRecord>& missions, double) {
    for (const MissionRecord& m : missions) csv.Write(m);
  };
  RunResult run = RunEpisodes(model, &controller, options, &recorder);
  csv.Commit();
  return run;
}

TEST(RunDirectoryTest, EpisodesCsvRoundTrip) {
  const Model model = testing::PaperModel();
  const ScopedTempDir temp("run_directory");
  const std::string dir = temp.path().string();
  const RunResult run = FlyAndRecord(model, dir, 3);
  ASSERT_FALSE(run.missions.empty());

  const std::string text = ReadText(dir + "/" + kEpisodesFile);
  EXPECT_EQ(text.substr(0, text.find('\n')), EpisodesCsvHeader());
  const std::vector<EpisodeRow> rows = ReadEpisodesCsv(dir);
  ASSERT_EQ(rows.size(), run.missions.size());
  std::string rewritten = EpisodesCsvHeader() + "\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const EpisodeRow expected = ToEpisodeRow(model, run.missions[i]);
    EXPECT_EQ(rows[i].episode, expected.episode);
    EXPECT_EQ(rows[i].uav, expected.uav);
    EXPECT_EQ(rows[i].outcome, expected.outcome);
    EXPECT_EQ(rows[i].collision_partner, expected.collision_partner);
    EXPECT_EQ(rows[i].arrival_time_s.has_value(), expected.arrival_time_s.has_value());
    EXPECT_EQ(FormatEpisodeRow(rows[i]), FormatEpisodeRow(expected));
    rewritten += FormatEpisodeRow(rows[i]);
  }
  EXPECT_EQ(rewritten, text);  // what is read, written again, is the file byte for byte
}

TEST(RunDirectoryTest, EpisodesCsvReaderRefusesOtherFiles) {
  const ScopedTempDir temp("run_directory");
  const std::string dir = temp.path().string();
  const std::string path = dir + "/" + kEpisodesFile;
  EXPECT_NE(ErrorOf([&] { ReadEpisodesCsv(dir); }).find("episodes.csv: cannot open"), std::string::npos);
  WriteText(path, "episode,uav\n");
  EXPECT_NE(ErrorOf([&] { ReadEpisodesCsv(dir); }).find("episodes.csv: line 1: header is not"), std::string::npos);
  WriteText(path, EpisodesCsvHeader() + "\n0,1,landing,success,,12.3,0,0.5\n");
  EXPECT_NE(ErrorOf([&] { ReadEpisodesCsv(dir); }).find("line 2: expected 9 fields, got 8"), std::string::npos);
  WriteText(path, EpisodesCsvHeader() + "\n0,x,landing,success,,12.3,0,0.5,1.0\n");
  EXPECT_NE(ErrorOf([&] { ReadEpisodesCsv(dir); }).find("line 2: not a number"), std::string::npos);
  WriteText(path, EpisodesCsvHeader() + "\n0,1,landing,collision:uav,uav2,,1,0.000000,-10.0\n");
  const std::vector<EpisodeRow> rows = ReadEpisodesCsv(dir);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].arrival_time_s.has_value());
  EXPECT_EQ(rows[0].collision_partner, "uav2");
  EXPECT_EQ(rows[0].boundary_exits, 1);
}

TEST(RunDirectoryTest, SummaryRoundTrip) {
  const Model model = testing::PaperModel();
  const ScopedTempDir temp("run_directory");
  const std::string dir = temp.path().string();
  const RunResult run = FlyAndRecord(model, dir, 2);

  nlohmann::json from_run;
  WriteSummaryMetrics(run, &model, &from_run);
  SummaryAccumulator missions;
  for (const MissionRecord& m : run.missions) missions.AddMission(m);
  for (double r : run.episode_rewards) missions.AddEpisodeReward(r);
  nlohmann::json streamed;
  WriteSummaryMetrics(missions, run, &model, &streamed);
  EXPECT_EQ(from_run, streamed);  // kept records and streamed ones give the same metrics
  EXPECT_TRUE(from_run.contains("missions_by_pad"));
  nlohmann::json without_model;
  WriteSummaryMetrics(run, nullptr, &without_model);
  EXPECT_FALSE(without_model.contains("missions_by_pad"));

  planners::PotentialController controller;
  RunSettings settings;
  settings.scenario_file = "data/scenarios/paper.yaml";
  settings.seed = 5;
  settings.episodes = 2;
  const nlohmann::json summary = RunSummaryJson(model, controller, settings, missions, run);
  EXPECT_EQ(summary.at("controller"), "potential");
  EXPECT_EQ(summary.at("counts"), from_run.at("counts"));
  EXPECT_FALSE(summary.contains("schema_version"));  // the file's, not the metrics'
  WriteSummaryFile(dir, summary);
  nlohmann::json versioned = summary;
  versioned["schema_version"] = kSummarySchemaVersion;
  EXPECT_EQ(ReadSummaryFile(dir), versioned);
  EXPECT_EQ(kSummarySchemaVersion, 2);

  WriteText(dir + "/" + kSummaryFile, "{not json");
  EXPECT_NE(ErrorOf([&] { ReadSummaryFile(dir); }).find("summary.json: malformed JSON"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadSummaryFile(dir + "/none"); }).find("summary.json: cannot open"), std::string::npos);
}

TEST(RunDirectoryTest, SummaryVersionsOneAndTwoAreReadOthersRefused) {
  const ScopedTempDir temp("run_directory");
  const std::string dir = temp.path().string();
  const std::string path = dir + "/" + kSummaryFile;
  // Version 1: the files of builds before the field existed.
  WriteText(path, "{\"controller\": \"potential\", \"uav_missions\": 6}\n");
  EXPECT_EQ(ReadSummaryFile(dir).at("uav_missions"), 6);
  for (const char* version : {"1", "2"}) {
    WriteText(path, std::string("{\"controller\": \"potential\", \"schema_version\": ") + version + "}\n");
    EXPECT_EQ(ReadSummaryFile(dir).at("controller"), "potential") << version;
  }
  // A newer (or nonsensical) version is refused in one line naming file and field.
  for (const char* version : {"3", "0", "-1", "\"2\"", "2.5", "null", "[2]"}) {
    WriteText(path, std::string("{\"controller\": \"potential\", \"schema_version\": ") + version + "}\n");
    EXPECT_EQ(ErrorOf([&] { ReadSummaryFile(dir); }),
              path + ": schema_version: value " + version + " is not supported (this build reads 1-2)")
        << version;
  }
  EXPECT_EQ(CheckSchemaVersion("f", nullptr, 2), 1);
  const nlohmann::json two = 2;
  EXPECT_EQ(CheckSchemaVersion("f", &two, 2), 2);
  EXPECT_EQ(ErrorOf([&] { CheckSchemaVersion("f", &two, 1); }),
            "f: schema_version: value 2 is not supported (this build reads 1-1)");
}

TEST(RunDirectoryTest, TrajectoriesAreListedAndRead) {
  const Model model = testing::PaperModel();
  const ScopedTempDir temp("run_directory");
  const std::string dir = temp.path().string();
  FlyAndRecord(model, dir, 2);
  WriteText(TrajectoriesDir(dir) + "/notes.txt", "not a trajectory\n");

  const std::map<long long, std::string> recorded = RecordedEpisodes(dir);
  ASSERT_EQ(recorded.size(), 2u);
  EXPECT_EQ(recorded.at(1), TrajectoriesDir(dir) + "/" + TrajectoryFileName(1));
  EXPECT_EQ(TrajectoryFileName(1), "episode_0001.jsonl");
  EXPECT_TRUE(RecordedEpisodes(dir + "/none").empty());

  int headers = 0;
  long long records = 0;
  ReadTrajectoryFile(
      recorded.at(0), [&](const nlohmann::json& h) { headers += h.at("episode").get<int>() == 0; },
      [&](const nlohmann::json& r, const std::string&) { records += r.at("t").get<long long>() == records; });
  EXPECT_EQ(headers, 1);
  EXPECT_GT(records, 10);

  // A file that is not a trajectory fails naming file and line.
  const std::string bad = TrajectoriesDir(dir) + "/bad.jsonl";
  auto read = [&] { ReadTrajectoryFile(bad, [](const nlohmann::json&) {}, [](const nlohmann::json&, const std::string&) {}); };
  WriteText(bad, "");
  EXPECT_NE(ErrorOf(read).find("bad.jsonl: header: empty file"), std::string::npos);
  WriteText(bad, "{\"t\": 0}\n");
  EXPECT_NE(ErrorOf(read).find("bad.jsonl: line 1: header: first record is not a header"), std::string::npos);
  const std::string header = ReadText(recorded.at(0)).substr(0, ReadText(recorded.at(0)).find('\n') + 1);
  WriteText(bad, header);
  EXPECT_NE(ErrorOf(read).find("no state records after the header"), std::string::npos);
  WriteText(bad, header + "{\"t\": 0}\n{\"t\": 2}\n");
  EXPECT_NE(ErrorOf(read).find("t: records are not t = 0, 1, 2, ... (record 1 has t = 2)"), std::string::npos);
  WriteText(bad, header + "{\"t\": 0}\n{\"t\": \n");
  EXPECT_NE(ErrorOf(read).find("bad.jsonl: line 3: malformed JSON"), std::string::npos);
  WriteText(bad, header + "{\"u\": 0}\n");
  EXPECT_NE(ErrorOf(read).find("bad.jsonl: line 2: unexpected record"), std::string::npos);
}

}  // namespace
}  // namespace vp::core
