#pragma once
/// Subcommands of the `vertiport` binary. Each lives in its own `*_command.cc` and registers
/// itself with VP_REGISTER_COMMAND; main() adds them all to the CLI and runs the selected one.

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdlib>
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

/// Upper bound of `--episodes`: a run keeps every mission record in memory (~100 bytes each).
constexpr long long kMaxEpisodes = 1'000'000;

/// The first line of a library's message, trailing blanks removed (no backtraces for users).
std::string OneLine(const std::string& text);

/// `--seed`: a decimal integer in [0, 2^64 - 1]; "-1" or "2^64 + 5" are errors, not wrapped
/// or saturated values.
inline CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const bool digits = !s.empty() && s.size() <= 20 &&
                            s.find_first_not_of("0123456789") == std::string::npos;
        // 18446744073709551615 is the largest; compare as strings of equal length.
        if (!digits || (s.size() == 20 && s > "18446744073709551615")) {
          return "value '" + s + "' must be an integer in [0, 18446744073709551615]";
        }
        return std::string();
      },
      "UINT64");
}

/// A bounded integer count (episodes, samples, queries): `[lo, hi]` with the value in the message.
inline CLI::Validator CountValidator(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(s.c_str(), &end, 10);
        if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
          return "value '" + s + "' must be an integer in [" + std::to_string(lo) + ", " +
                 std::to_string(hi) + "]";
        }
        return std::string();
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

/// A real number in [lo, hi]; NaN and infinities are rejected (CLI::Range lets NaN through).
inline CLI::Validator RealRange(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end != '\0' || !(v >= lo && v <= hi)) {
          return "value '" + s + "' must be a number in [" + CLI::detail::to_string(lo) + ", " +
                 CLI::detail::to_string(hi) + "]";
        }
        return std::string();
      },
      "FLOAT in [" + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]");
}

// Defined in their own command files.
void RegisterValidateGeometry(CLI::App* root, CommandList* commands);
void RegisterExportOctomap(CLI::App* root, CommandList* commands);

}  // namespace vp::apps

/// In a command's source file, at namespace scope: `VP_REGISTER_COMMAND(40, vp::apps::RegisterRun);`
#define VP_REGISTER_COMMAND(order, fn) \
  static const ::vp::apps::CommandRegistrar VP_COMMAND_CONCAT(vp_command_registrar_, __LINE__)(order, fn)
#define VP_COMMAND_CONCAT_INNER(a, b) a##b
#define VP_COMMAND_CONCAT(a, b) VP_COMMAND_CONCAT_INNER(a, b)
