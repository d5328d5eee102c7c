// The `vertiport` binary: one entry point, one subcommand per task (SPEC section 7).

#include "apps/command.h"
#include "core/base/config_reader.h"

#include <algorithm>
#include <exception>
#include <iostream>
#include <utility>

namespace vp::apps {
namespace {
std::vector<std::pair<int, RegisterFn>>& Registry() {
  static std::vector<std::pair<int, RegisterFn>> registry;
  return registry;
}
}  // namespace

CommandRegistrar::CommandRegistrar(int order, RegisterFn fn) { Registry().emplace_back(order, fn); }

std::vector<RegisterFn> RegisteredCommands() {
  auto entries = Registry();
  std::stable_sort(entries.begin(), entries.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<RegisterFn> out;
  for (const auto& e : entries) out.push_back(e.second);
  return out;
}

}  // namespace vp::apps

int main(int argc, char** argv) {
  CLI::App root{"Vertiport testbed: multi-UAV takeoff and landing at portable vertiports"};
  root.require_subcommand(1);
  vp::apps::CommandList commands;
  for (vp::apps::RegisterFn fn : vp::apps::RegisteredCommands()) fn(&root, &commands);

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  }
  // Bad user input exits 2, anything else that went wrong exits 1; both as one line.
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
