#pragma once
/// Subcommands of the `vertiport` binary. Each lives in its own source file and registers
/// itself on the root CLI11 app; main() runs the one that was selected.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace vp::apps {

/// A registered subcommand: its CLI11 node and the function that runs it (returns exit code).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

using CommandList = std::vector<Command>;

void RegisterValidateGeometry(CLI::App* root, CommandList* commands);
void RegisterGeometryDistances(CLI::App* root, CommandList* commands);
void RegisterExportOctomap(CLI::App* root, CommandList* commands);
void RegisterRun(CLI::App* root, CommandList* commands);

}  // namespace vp::apps
