// The `vertiport` binary: one entry point, one subcommand per task (SPEC section 7).

#include "apps/command.h"
#include "core/io/config_reader.h"

#include <exception>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App root{"Vertiport testbed: multi-UAV takeoff and landing at portable vertiports"};
  root.require_subcommand(1);
  vp::apps::CommandList commands;
  vp::apps::RegisterValidateGeometry(&root, &commands);
  vp::apps::RegisterGeometryDistances(&root, &commands);
  vp::apps::RegisterExportOctomap(&root, &commands);
  vp::apps::RegisterRun(&root, &commands);

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  }
  try {
    for (const vp::apps::Command& c : commands) {
      if (c.app->parsed()) return c.run();
    }
  } catch (const vp::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
