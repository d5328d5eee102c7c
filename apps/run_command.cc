// `vertiport run`: fly a controller through N seeded episodes; write summary.json,
// episodes.csv and (with --record) one trajectory JSONL per episode.

#include "apps/command.h"
#include "apps/controller_factory.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "core/metrics.h"
#include "core/run_directory.h"
#include "core/runner.h"
#include "core/trajectory_recorder.h"
#include "planners/ompl_config.h"
#include "planners/orca.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

namespace vp::apps {
namespace {

struct RunArgs {
  std::string scenario;
  std::string controller;
  SafetyOptions safety;
  std::int64_t episodes = 100;
  std::uint64_t seed = 0;
  bool seed_given = false;
  std::string out;
  bool record = false;
  bool force = false;
};

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void operator()(std::int64_t done, std::int64_t total) {
    if (!enabled_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const int width = 30;
    const int filled = static_cast<int>(width * done / std::max<std::int64_t>(total, 1));
    std::fprintf(stderr, "\r[%s%s] %lld/%lld episodes  %.1f episodes/s", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), (long long)done, (long long)total,
                 s > 0 ? done / s : 0.0);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

/// The range each controller of the run observed with, m (core::ObservationOptions): the
/// scenario's `sensing_range` binds only controllers without a range of their own, so a
/// learned policy reports the range stored in its file here, whatever the scenario says.
nlohmann::json SensingRanges(const core::Model& model, const core::Controller& controller) {
  auto value = [](double r) { return std::isinf(r) ? nlohmann::json("inf") : nlohmann::json(r); };
  nlohmann::json j = {{"scenario", model.config().sensing_range},
                      {"controller", value(controller.SensingRange(model))}};
  if (const auto* layer = dynamic_cast<const safety::SafetyLayer*>(&controller)) {
    j["safety_layer"] = value(layer->LayerSensingRange(model));
  }
  return j;
}

int Run(const RunArgs& args) {
  const core::Model model = core::Model::Load(args.scenario);
  std::unique_ptr<core::Controller> controller =
      ApplySafety(MakeController(args.controller, model), args.safety);
  // The run owns --out: everything goes to a staging directory renamed into place at the end.
  io::OutputDirectory out_dir(args.out, args.force);
  const std::string staging = out_dir.staging();

  std::unique_ptr<core::TrajectoryRecorder> recorder;
  if (args.record) {
    const std::string dir = core::TrajectoriesDir(staging);
    io::EnsureWritableDirectory(dir);
    recorder = std::make_unique<core::TrajectoryRecorder>(dir, model.config().name, controller->name());
    recorder->set_controller(controller.get());  // the safety layer marks its interventions
  }

  // Mission records are streamed into episodes.csv and the summary's accumulator as episodes
  // finish, so memory stays bounded however many episodes are flown.
  core::EpisodesCsvWriter csv(staging, model);
  core::SummaryAccumulator accumulator;
  core::RunOptions options;
  options.episodes = args.episodes;
  options.seed = args.seed_given ? args.seed : model.config().seed;
  options.keep_missions = false;
  options.on_episode = [&](const std::vector<core::MissionRecord>& missions, double reward) {
    for (const core::MissionRecord& m : missions) {
      csv.Write(m);
      accumulator.AddMission(m);
    }
    accumulator.AddEpisodeReward(reward);
  };
  ProgressBar progress(::isatty(STDERR_FILENO));
  const core::RunResult run = core::RunEpisodes(
      model, controller.get(), options, recorder.get(),
      [&progress](std::int64_t d, std::int64_t t) { progress(d, t); });

  const core::RunSummary summary = accumulator.Summary();
  core::RunSettings settings;
  settings.scenario_file = args.scenario;
  settings.safety = args.safety.layer;
  const std::optional<safety::SafetyConfig> safety_config = safety::ParseSafetySpec(args.safety.layer);
  if (safety_config) settings.safety_params = safety::SafetyParamsJson(*safety_config);
  settings.sensing_range_m = SensingRanges(model, *controller);
  settings.seed = options.seed;
  settings.episodes = args.episodes;
  csv.Commit();
  core::WriteSummaryFile(staging, core::RunSummaryJson(model, *controller, settings, accumulator, run));
  out_dir.Commit();
  std::cout << core::FormatSummaryTable(
      summary, run,
      controller->name() + " on " + model.config().name + ": " + std::to_string(args.episodes) +
          " episodes, seed " + std::to_string(options.seed) + ", safety " + args.safety.layer);
  std::cout << "wrote " << args.out << "/summary.json, " << args.out << "/episodes.csv"
            << (args.record ? ", " + args.out + "/trajectories/" : "") << "\n";
  return 0;
}

}  // namespace

void RegisterRun(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* app = root->add_subcommand("run", "Fly a controller through seeded episodes");
  app->add_option("--scenario", args->scenario, "scenario file")->required();
  app->add_option("--controller", args->controller,
                  Controllers().Usages(" | ") + "\n" + planners::OmplParamsHelp() + planners::OrcaParamsHelp())
      ->required();
  AddSafetyOptions(app, &args->safety);
  app->add_option("--episodes", args->episodes, "number of episodes")
      ->check(CountValidator(1, kMaxEpisodes))
      ->capture_default_str();
  app->add_option("--seed", args->seed, "episode seed (default: the scenario's)")
      ->check(SeedValidator())
      ->each([args](const std::string&) { args->seed_given = true; });
  app->add_option("--out", args->out, "output directory")->required();
  app->add_flag("--record", args->record, "write one trajectory JSONL per episode");
  app->add_flag("--force", args->force,
                "replace a non-empty --out directory (otherwise refused; the new run's files "
                "replace it as a whole)");
  commands->push_back({app, [args]() { return Run(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(40, vp::apps::RegisterRun);
