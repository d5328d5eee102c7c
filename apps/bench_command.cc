// `vertiport bench --suite FILE --out DIR [--episodes N]`: every controller of a suite on the
// base scenario and on each value of each swept axis, the same seeded episodes for all; writes
// cells.csv, cells.json and paired.csv (scripts/bench-figures.py draws the figures). Under
// `mpirun -np N` the ranks share the episode blocks and rank 0 writes the same files.

#include "apps/bench/bench.h"
#include "apps/ranks/ranks.h"
#include "apps/bench/suite.h"
#include "apps/command.h"
#include "apps/controller_factory.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"

#ifdef VP_WITH_LEARNING
#include "learning/provenance.h"
#endif

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

namespace vp::apps {
namespace {

struct BenchArgs {
  std::string suite;
  std::string out;
  std::int64_t episodes = 0;
  bool force = false;
  bool quiet = false;
};

std::unique_ptr<core::Controller> MakeSuiteController(const bench::SuiteController& c, const core::Model& model) {
  SafetyOptions safety;
  safety.layer = c.safety_resolved;
  return ApplySafety(MakeController(c.controller_resolved, model), safety);
}

// The network fields the runs of a multi-seed row must share: what the policy observes.
nlohmann::json PolicyNetwork(const std::string& file) {
#ifdef VP_WITH_LEARNING
  return learning::DescribePolicy(file).at("network");
#else
  (void)file;
  return nlohmann::json::object();
#endif
}

// Every controller is made once on the base scenario before anything runs, so a missing policy
// file or a bad safety spec is reported against the suite, not after an hour of sweeps. The
// policy files of a multi-seed row must agree in encoder and sensing range (one recipe's seeds).
void CheckControllers(const bench::Suite& suite) {
  const core::Model model = core::Model::Load(suite.scenario);
  for (std::size_t i = 0; i < suite.controllers.size(); ++i) {
    const bench::SuiteController& c = suite.controllers[i];
    const std::string field = suite.file + ": controllers[" + std::to_string(i) + "]";
    for (int r = 0; r < c.runs(); ++r) {
      try {
        MakeSuiteController(c.Run(r), model);
      } catch (const io::ConfigError& e) {
        throw io::ConfigError(c.multi_seed() ? field + ".policies[" + std::to_string(r) + "]: " + e.what()
                                             : field + ": " + e.what());
      }
    }
    try {
      bench::CheckRunNetworks(c, PolicyNetwork);
    } catch (const io::ConfigError& e) {
      throw io::ConfigError(field + "." + e.what());
    }
  }
}

int Bench(const BenchArgs& args) {
  ranks::Ranks ranks;
  // Setup on every rank (the suite), the output directory on rank 0; all ranks then agree
  // whether to go on, so that a bad suite never leaves a rank waiting for the others.
  std::unique_ptr<bench::Suite> suite;
  std::unique_ptr<io::OutputDirectory> out_dir;
  int setup = 0;
  std::string error;
  try {
    suite = std::make_unique<bench::Suite>(bench::LoadSuite(args.suite, Controllers(), args.episodes));
    CheckControllers(*suite);
    if (ranks.root()) out_dir = std::make_unique<io::OutputDirectory>(args.out, args.force);
  } catch (const io::ConfigError& e) {
    setup = 2;
    error = e.what();
  } catch (const std::exception& e) {
    setup = 1;
    error = OneLine(e.what());
  }
  const int agreed = ranks.MaxOverRanks(setup);
  if (agreed != 0) {
    if (ranks.root() && setup != 0) {
      if (setup == 2) throw io::ConfigError(error);
      throw std::runtime_error(error);
    }
    return agreed;  // the root reports; the other ranks leave quietly with the same code
  }

  bench::BenchOptions options;
  options.progress = !args.quiet;
  std::vector<bench::Cell> cells;
  std::vector<std::size_t> units_per_rank;
  try {
    cells = bench::RunBench(*suite, MakeSuiteController, ranks, options, &units_per_rank);
  } catch (const std::exception& e) {
    if (ranks.size() == 1) throw;
    std::cerr << "error: vertiport bench: rank " << ranks.rank() << ": " << OneLine(e.what()) << "\n";
    ranks.Abort(1);
  }
  if (!ranks.root()) return 0;

  const std::string staging = out_dir->staging();
  bench::WriteCellsCsv(*suite, cells, staging + "/cells.csv", options.bootstrap_replicates);
  bench::WriteCellsJson(*suite, cells, staging + "/cells.json");
  bench::WritePairedCsv(*suite, cells, options.bootstrap_replicates, staging + "/paired.csv");
  out_dir->Commit();
  std::int64_t episodes = 0;
  for (const bench::Cell& c : cells) episodes += c.episodes;
  std::string split;
  for (const std::size_t n : units_per_rank) split += (split.empty() ? "" : ", ") + std::to_string(n);
  std::cout << "bench: " << cells.size() << " cells, " << episodes << " episodes, seed " << suite->seed
            << (ranks.size() > 1 ? ", " + std::to_string(ranks.size()) + " ranks (blocks run: " + split + ")"
                                 : std::string())
            << "\n"
            << "wrote " << args.out << "/cells.csv, " << args.out << "/cells.json, " << args.out
            << "/paired.csv\n";
  return 0;
}

}  // namespace

void RegisterBench(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* app = root->add_subcommand(
      "bench", "Every controller of a suite on the base scenario and on each swept axis value "
               "(cells.csv, cells.json, paired.csv); runs under mpirun too");
  app->add_option("--suite", args->suite, "suite file (YAML; see README, section Bench)")->required();
  app->add_option("--out", args->out, "output directory")->required();
  app->add_option("--episodes", args->episodes,
                  "episodes of every cell, base and sweeps (default: the suite's)")
      ->check(CountValidator(1, 1000000));
  app->add_flag("--force", args->force, "replace a non-empty --out directory");
  app->add_flag("--quiet", args->quiet, "no progress line on stderr");
  commands->push_back({app, [args]() { return Bench(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(45, vp::apps::RegisterBench);
