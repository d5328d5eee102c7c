// `vertiport validate-geometry`: closed form and FCL against CGAL exact ground truth.

#include "apps/command.h"
#include "core/base/config_reader.h"
#include "geometry/validation.h"

#include <iostream>
#include <memory>
#include <string>

namespace vp::apps {

void RegisterValidateGeometry(CLI::App* root, CommandList* commands) {
  auto options = std::make_shared<geometry::ValidationOptions>();
  CLI::App* app = root->add_subcommand(
      "validate-geometry",
      "Random sphere/cylinder configurations through the closed form, FCL and CGAL exact "
      "arithmetic; exit code 0 only if the closed form agrees with CGAL");
  app->add_option("--samples", options->samples, "number of random configurations, > 0")
      ->capture_default_str();
  app->add_option("--seed", options->seed, "random seed")->capture_default_str();
  app->add_option("--delta", options->delta, "collision margin delta, m, >= 0")
      ->capture_default_str();
  commands->push_back({app, [options]() {
    if (options->samples <= 0) {
      throw io::ConfigError("--samples: value " + std::to_string(options->samples) +
                            " must be > 0");
    }
    io::CheckNumber(options->delta, io::Bound::kNonNegative, "--delta");
    const geometry::ValidationReport report = geometry::ValidateGeometry(*options);
    geometry::PrintValidationReport(report, *options, std::cout);
    return report.passed ? 0 : 1;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(10, vp::apps::RegisterValidateGeometry);
