// `vertiport params TABLE`: every key of one configuration table (scenario, safety layer,
// OMPL planners, ORCA, training, federation, bench suite) with its unit, range, default and meaning,
// from the parameter table the readers themselves use; `--markdown` prints the table the docs
// carry (scripts/docs-tables.py writes it into docs/ and its test checks it is current).

#include "apps/bench/suite.h"
#include "apps/command.h"
#include "base/param_table.h"
#include "core/scenario.h"
#include "planners/ompl_config.h"
#include "planners/orca.h"
#include "safety/safety_spec.h"
#ifdef VP_WITH_LEARNING
#include "apps/federated/federation.h"
#include "learning/train_config.h"
#endif

#include <iostream>
#include <map>
#include <memory>
#include <string>

namespace vp::apps {
namespace {

struct ParamsArgs {
  std::string table;
  bool markdown = false;
};

// Each table's Markdown, by name.
std::map<std::string, std::string (*)()> Tables() {
  std::map<std::string, std::string (*)()> tables = {
      {"scenario", &core::ScenarioParamsMarkdown},
      {"safety", &safety::SafetyParamsMarkdown},
      {"ompl", &planners::OmplParamsMarkdown},
      {"suite", [] { return io::ParamsMarkdown(bench::SuiteParams(), {{"default", bench::SuiteConfig()}}); }},
      {"orca", &planners::OrcaParamsMarkdown},
  };
#ifdef VP_WITH_LEARNING
  tables["train"] = [] { return io::ParamsMarkdown(learning::TrainParams(), {{"default", learning::TrainConfig()}}); };
  tables["federation"] = [] {
    return "Top level:\n\n" + io::ParamsMarkdown(federated::FederationParams(), {{"default", federated::Federation()}}) +
           "\nEach entry of `clients`:\n\n" +
           io::ParamsMarkdown(federated::ClientParams(), {{"default", federated::Client()}});
  };
#endif
  return tables;
}

int RunParams(const ParamsArgs& args) {
  const auto tables = Tables();
  const auto it = tables.find(args.table);
  if (it == tables.end()) {
    std::string known;
    for (const auto& [name, fn] : tables) known += (known.empty() ? "" : ", ") + name;
    std::cerr << "error: TABLE: value '" << args.table << "' is not a table (known: " << known << ")\n";
    return 2;
  }
  std::cout << it->second();
  return 0;
}

}  // namespace

void RegisterParams(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<ParamsArgs>();
  CLI::App* app = root->add_subcommand("params", "Print the keys of a configuration table (units, ranges, defaults)");
  app->add_option("TABLE", args->table, "scenario, safety, ompl, orca, train, federation or suite")->required();
  app->add_flag("--markdown", args->markdown, "Markdown, as the docs carry it (the default and, for now, only format)");
  commands->push_back({app, [args]() { return RunParams(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(97, vp::apps::RegisterParams);
