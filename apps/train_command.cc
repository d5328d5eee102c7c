// `vertiport train`: PPO-GAE training of the DREAM or NNO policy (learning/ must be built);
// with --federated, FedAvg across the vertiport edge servers of a federation file (under
// `mpirun -np K`, one client per rank).

#include "apps/command.h"
#include "apps/version.h"

#ifdef VP_WITH_LEARNING
#include "apps/controller_factory.h"
#include "apps/federated/federation.h"
#include "apps/ranks/ranks.h"
#include "base/config_reader.h"
#include "learning/trainer.h"

#include <unistd.h>

#include <iostream>
#include <filesystem>
#include <memory>

namespace vp::apps {

void RegisterTrain(CLI::App* root, CommandList* commands) {
  struct Args {
    std::string algo = "dream";
    std::string config;
    std::string expert;
    SafetyOptions expert_safety;
    learning::TrainRequest request;
    std::string federated;
    int rounds = -1;
    bool central = false;
    std::string only;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root->add_subcommand("train", "Train a DREAM (DeepSet) or NNO policy with PPO-GAE");
  app->footer("Keys of a --config file (vertiport params --markdown train; OUT/train_config.json echoes them):\n" +
              io::ParamsHelp(learning::TrainParams(), learning::TrainConfig()));
  app->add_option("--algo", args->algo, "dream | nno (required without --federated)")
      ->check(CLI::IsMember({"dream", "nno"}));
  app->add_option("--scenario", args->request.scenario, "scenario file (required without --federated)");
  app->add_option("--steps", args->request.env_steps,
                  "environment steps to train for (required without --federated)")
      ->check(CountValidator(1, 10'000'000'000LL));
  app->add_option("--seed", args->request.seed, "training seed")->check(SeedValidator())->capture_default_str();
  app->add_option("--out", args->request.out_dir, "output directory")->required();
  app->add_option("--config", args->config, "training config YAML (default: Table I values)");
  app->add_flag("--resume", args->request.resume, "continue from the checkpoint OUT/checkpoint.json names");
  app->add_flag("--force", args->request.force,
                "without --resume: replace another run's files in a non-empty --out");
  app->add_option("--bc", args->request.bc_demos, "demonstrations file for a behaviour-cloning warm start");
  app->add_option("--init", args->request.init_policy,
                  "policy file to start from (its weights and input statistics; the config's "
                  "architecture must match): PPO fine-tuning of a trained policy");
  app->add_option("--expert", args->expert,
                  "expert controller for DAgger rounds (config dagger_rounds): " + Controllers().Usages(" | "));
  AddSafetyOptions(app, &args->expert_safety, "--expert-safety");
  app->add_option("--federated", args->federated,
                  "federation file (data/federated/*.yaml): FedAvg across its clients, one per MPI "
                  "rank under mpirun, all in one process otherwise");
  app->add_option("--rounds", args->rounds, "with --federated: rounds to run (overrides the file)")
      ->check(CLI::Range(0, 100000));
  app->add_flag("--central", args->central,
                "with --federated: one trainer on the union of the clients' worlds (no averaging)");
  app->add_option("--only", args->only, "with --federated: this client trains alone (no averaging)");
  commands->push_back({app, [args, app]() {
    if (!args->federated.empty()) {
      for (const char* flag : {"--algo", "--scenario", "--steps", "--seed", "--config", "--bc", "--init", "--expert"}) {
        if (app->count(flag) > 0) {
          throw io::ConfigError(std::string(flag) + ": given with --federated (the federation file "
                                "sets it per client)");
        }
      }
      if (args->central && !args->only.empty()) {
        throw io::ConfigError("--central: cannot be combined with --only");
      }
      federated::FederationRequest request;
      request.out_dir = args->request.out_dir;
      request.resume = args->request.resume;
      request.force = args->request.force;
      request.rounds = args->rounds;
      request.mode = args->central ? federated::Mode::kCentral
                     : args->only.empty() ? federated::Mode::kFederated : federated::Mode::kAlone;
      request.only = args->only;
      request.make_expert = [](const std::string& name, const core::Model& model) {
        return MakeController(name, model);
      };
      ranks::Ranks ranks;
      const federated::Federation f = federated::LoadFederation(args->federated);
      return federated::RunFederation(f, request, ranks);
    }
    for (const char* flag : {"--rounds", "--central", "--only"}) {
      if (app->count(flag) > 0) throw io::ConfigError(std::string(flag) + ": needs --federated FILE");
    }
    if (args->request.scenario.empty()) throw io::ConfigError("--scenario: required (or --federated FILE)");
    if (app->count("--steps") == 0) throw io::ConfigError("--steps: required (or --federated FILE)");
    if (app->count("--algo") == 0) throw io::ConfigError("--algo: required (or --federated FILE)");
    learning::TrainConfig config;
    if (!args->config.empty()) config = learning::LoadTrainConfig(args->config);
    if (!args->config.empty() && config.algo != args->algo) {
      throw io::ConfigError(args->config + ": algo: value '" + config.algo +
                            "' contradicts --algo " + args->algo);
    }
    config.algo = args->algo;
    args->request.progress = true;
    args->request.recipe = args->config.empty() ? "defaults" : std::filesystem::path(args->config).stem().string();
    args->request.commit = VersionCommit();
    std::unique_ptr<core::Model> expert_model;
    std::unique_ptr<core::Controller> expert;
    if (!args->expert.empty()) {
      expert_model = std::make_unique<core::Model>(core::Model::Load(args->request.scenario));
      expert = ApplySafety(MakeController(args->expert, *expert_model), args->expert_safety);
      args->request.expert = expert.get();
    }
    const learning::TrainOutcome out = learning::Train(config, args->request);
    std::cout << (out.diverged ? "stopped (diverged)" : "done") << ": " << out.iterations
              << " iterations, " << out.env_steps << " env steps, " << out.agent_steps
              << " agent steps in " << out.wall_time_s << " s; policy " << out.policy_path << "\n";
    return out.diverged ? 1 : 0;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(70, vp::apps::RegisterTrain);
#endif
