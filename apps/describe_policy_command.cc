// `vertiport describe-policy FILE [--json]`: what a policy file is and how it was made: its
// network, its provenance (learning/provenance.h: recipe, phases, training worlds, seed,
// commit) and the label the tables show for it. A file without provenance says so.

#include "apps/command.h"

#ifdef VP_WITH_LEARNING
#include "learning/provenance.h"

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <string>

namespace vp::apps {
namespace {

struct DescribeArgs {
  std::string file;
  bool json = false;
};

int RunDescribePolicy(const DescribeArgs& args) {
  const nlohmann::json out = learning::DescribePolicy(args.file);
  const nlohmann::json& provenance = out["provenance"];
  if (args.json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << args.file << ": " << out["label"].get<std::string>() << "\n"
            << "network: " << out["network"].dump() << "\n";
  if (provenance.is_null()) {
    std::cout << "provenance: none recorded (written before policy files carried it)\n";
    return 0;
  }
  std::cout << "recipe: " << provenance.value("recipe", "?") << ", seed " << provenance.value("seed", nlohmann::json()).dump()
            << ", commit " << provenance.value("commit", "?") << "\n";
  int k = 0;
  for (const nlohmann::json& phase : provenance.value("phases", nlohmann::json::array())) {
    std::cout << "phase " << ++k << ": " << phase.dump() << "\n";
  }
  std::cout << "training worlds: " << provenance.value("training_worlds", nlohmann::json()).dump() << "\n";
  return 0;
}

}  // namespace

void RegisterDescribePolicy(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<DescribeArgs>();
  CLI::App* app = root->add_subcommand("describe-policy", "Print a policy file's network, provenance and label");
  app->add_option("FILE", args->file, "policy file (.pt)")->required();
  app->add_flag("--json", args->json, "as one JSON object (keys: file, label, network, provenance)");
  commands->push_back({app, [args]() { return RunDescribePolicy(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(75, vp::apps::RegisterDescribePolicy);
#endif
