#pragma once
/// Subcommands of the `vertiport` binary. Each lives in its own `*_command.cc` and registers
/// itself with VP_REGISTER_COMMAND; main() adds them all to the CLI and runs the selected one.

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
using RegisterFn = void (*)(CLI::App* root, CommandList* commands);

/// All registration functions, in the order `order` (help output order).
std::vector<RegisterFn> RegisteredCommands();

struct CommandRegistrar {
  CommandRegistrar(int order, RegisterFn fn);
};

// Defined in their own command files.
void RegisterValidateGeometry(CLI::App* root, CommandList* commands);
void RegisterExportOctomap(CLI::App* root, CommandList* commands);

}  // namespace vp::apps

/// In a command's source file, at namespace scope: `VP_REGISTER_COMMAND(40, vp::apps::RegisterRun);`
#define VP_REGISTER_COMMAND(order, fn) \
  static const ::vp::apps::CommandRegistrar VP_COMMAND_CONCAT(vp_command_registrar_, __LINE__)(order, fn)
#define VP_COMMAND_CONCAT_INNER(a, b) a##b
#define VP_COMMAND_CONCAT(a, b) VP_COMMAND_CONCAT_INNER(a, b)
