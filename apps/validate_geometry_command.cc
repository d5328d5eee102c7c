// `vertiport validate-geometry`: closed form and FCL against CGAL exact ground truth.

#include "apps/command.h"
#include "base/config_reader.h"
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
  app->add_option("--samples", options->samples, "number of random configurations")
      ->check(CountValidator(1, 1'000'000'000LL))
      ->capture_default_str();
  app->add_option("--seed", options->seed, "random seed")->check(SeedValidator())->capture_default_str();
  // The margin is sampled around the structure's metre scale; beyond 10 m the exact reference's
  // numbers grow huge (GMP runs for minutes) and the cases say nothing about the vertiport.
  app->add_option("--delta", options->delta, "collision margin delta, m, in [0, 10]")
      ->check(RealRange(0.0, 10.0))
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
