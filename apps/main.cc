// The `vertiport` binary: one entry point, one subcommand per task (SPEC section 7).

#include "apps/command.h"
#include "apps/version.h"
#include "base/config_reader.h"
#include "base/format.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <iostream>
#include <new>
#include <string>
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

std::string OneLine(const std::string& text) {
  // Library messages may carry a backtrace (LibTorch) or several lines (CLI11): the user gets
  // the first line only, with no trailing blanks.
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
  return line;
}

}  // namespace vp::apps

namespace {

// Messages quote user input (a YAML parser's "unknown escape character" quotes a newline): the
// whole message is kept, on one line, with control characters escaped.
std::string EscapeControl(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (u < 0x20 || u == 0x7f) out += vp::io::Format("\\x%02x", u);
    else out += c;
  }
  return out;
}

// "vertiport run" for the subcommand the user typed, "vertiport" before one was recognised.
std::string CommandName(const CLI::App& root) {
  for (const CLI::App* sub : root.get_subcommands()) return "vertiport " + sub->get_name();
  return "vertiport";
}

// Flushes stdout and reports a failed write (a full disk, a closed pipe): output that did not
// arrive must not end in exit code 0.
int CheckStdout(int code) {
  errno = 0;
  std::cout.flush();
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::cerr << "error: stdout: write: " << (errno ? std::strerror(errno) : "failed") << "\n";
    return code == 0 ? 1 : code;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App root{"Vertiport testbed: multi-UAV takeoff and landing at portable vertiports"};
  root.set_version_flag("--version", vp::apps::VersionLine(),
                        "Print the version and the git commit of the build and exit");
  root.require_subcommand(1);
  // An option given twice is an error, not "the last one wins": subcommands inherit this.
  root.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::Throw);
  vp::apps::CommandList commands;
  for (vp::apps::RegisterFn fn : vp::apps::RegisteredCommands()) fn(&root, &commands);

  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    // Command-line mistakes are bad input like any other: exit 2, one line.
    std::cerr << "error: " << CommandName(root) << ": command line: "
              << vp::apps::OneLine(e.what()) << " (see --help)\n";
    return 2;
  }
  // Bad user input exits 2, anything else that went wrong exits 1; both as one line.
  try {
    for (const vp::apps::Command& c : commands) {
      if (c.app->parsed()) return CheckStdout(c.run());
    }
  } catch (const vp::io::ConfigError& e) {
    CheckStdout(2);
    std::cerr << "error: " << EscapeControl(e.what()) << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: " << CommandName(root) << ": out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    CheckStdout(1);
    std::cerr << "error: " << vp::apps::OneLine(e.what()) << "\n";
    return 1;
  }
  return 1;
}
