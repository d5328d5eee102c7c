// `vertiport demos`: fly an expert controller and record, for every step of its successful
// missions, the learned policies' observation and the applied action (core/demonstrations.h).

#include "apps/command.h"
#include "apps/controller_factory.h"
#include "core/demonstrations.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "core/metrics.h"

#include <filesystem>
#include <iostream>
#include <memory>

namespace vp::apps {

void RegisterDemos(CLI::App* root, CommandList* commands) {
  struct Args {
    std::string controller, scenario, out;
    std::int64_t episodes = 100;
    std::uint64_t seed = 1;
    SafetyOptions safety;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root->add_subcommand("demos", "Record expert demonstrations for behaviour cloning");
  app->add_option("--controller", args->controller, "expert controller: " + Controllers().Usages(" | "))->required();
  AddSafetyOptions(app, &args->safety);
  app->add_option("--scenario", args->scenario, "scenario file")->required();
  app->add_option("--episodes", args->episodes, "episodes to fly")
      ->check(CountValidator(1, kMaxEpisodes))
      ->capture_default_str();
  app->add_option("--seed", args->seed, "episode seed")->check(SeedValidator())->capture_default_str();
  app->add_option("--out", args->out, "demonstrations file to write")->required();
  commands->push_back({app, [args]() {
    if (args->episodes <= 0) {
      throw io::ConfigError("--episodes: value " + std::to_string(args->episodes) + " must be > 0");
    }
    const core::Model model = core::Model::Load(args->scenario);
    std::unique_ptr<core::Controller> controller =
        ApplySafety(MakeController(args->controller, model), args->safety);
    const auto parent = std::filesystem::path(args->out).parent_path();
    if (!parent.empty()) io::EnsureWritableDirectory(parent.string());
    core::DemonstrationRecorder recorder;
    core::RunOptions options;
    options.episodes = args->episodes;
    options.seed = args->seed;
    const core::RunResult run = core::RunEpisodes(model, controller.get(), options, &recorder);
    core::WriteDemonstrations(args->out, recorder.demonstrations());
    const core::RunSummary s = core::Summarise(run);
    const core::Interval ci = core::WilsonInterval(s.successes, s.uav_missions);
    std::cout << "demonstrator " << controller->name() << ": " << s.successes << " / "
              << s.uav_missions << " missions succeeded (" << 100.0 * s.successes / s.uav_missions
              << " %, 95 % Wilson [" << 100.0 * ci.lo << ", " << 100.0 * ci.hi << "])\n"
              << "wrote " << recorder.demonstrations().size() << " UAV steps of "
              << recorder.missions_kept() << " successful missions to " << args->out << "\n";
    return 0;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(50, vp::apps::RegisterDemos);
