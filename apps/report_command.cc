// `vertiport report`: the head-to-head table (paper Table II / Fig. 6 layout) from the
// summary.json of several `vertiport run` directories, with the paper's rows for reference.

#include "apps/command.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/format.h"
#include "core/run_directory.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

namespace vp::apps {
namespace {

nlohmann::json ReadSummary(const std::string& dir) { return core::ReadSummaryFile(dir); }

std::string Pct(const nlohmann::json& rate) {
  return io::Format("%.1f [%.1f, %.1f]", 100.0 * rate.at("rate").get<double>(),
                100.0 * rate.at("ci95").at(0).get<double>(), 100.0 * rate.at("ci95").at(1).get<double>());
}

// How the safety layer handled each UAV step of the runs that had one: which solver path, how
// often the fallback applied, and the latency per UAV step.
std::string SafetyTable(const std::vector<std::string>& dirs) {
  std::ostringstream out;
  bool any = false;
  for (const std::string& dir : dirs) {
    const nlohmann::json j = ReadSummary(dir);
    if (!j.contains("safety_stats")) continue;
    if (!any) {
      out << "\n| controller | safety | UAV steps | nominal safe % | certified % | Ipopt % | "
             "certified infeasible % | fallbacks | latency p50 / p99 / max ms |\n"
             "|---|---|---|---|---|---|---|---|---|\n";
      any = true;
    }
    try {
      const nlohmann::json& s = j.at("safety_stats");
      const nlohmann::json& p = s.at("paths");
      const nlohmann::json& latency = s.at("latency_ms");
      const double n = std::max<double>(1.0, s.at("uav_steps").get<double>());
      auto pct = [&](const char* path) { return 100.0 * p.value(path, 0.0) / n; };
      out << "| " << j.at("controller").get<std::string>() << " | "
          << j.at("safety").get<std::string>() << " | "
          << io::Format("%lld | %.2f | %.2f | %.3f | %.2f | %lld | %.4f / %.4f / %.2f |\n",
                        (long long)s.at("uav_steps").get<std::int64_t>(), pct("nominal_safe"),
                        pct("analytic"), pct("ipopt"), pct("certified_infeasible"),
                        (long long)s.at("fallbacks").get<std::int64_t>(),
                        latency.at("p50").get<double>(), latency.at("p99").get<double>(),
                        latency.at("max").get<double>());
    } catch (const nlohmann::json::exception& e) {
      throw io::ConfigError(dir + "/summary.json: safety_stats: " + e.what());
    }
  }
  return out.str();
}

std::string Table(const std::vector<std::string>& dirs) {
  std::ostringstream out;
  out << "| controller | safety | information | missions | success % [95 % CI] | collision % | uav-uav | "
         "uav-structure | uav-nce | timeout % | arrival s (mean ± std) | median | p5-p95 | "
         "wall s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& dir : dirs) {
    const nlohmann::json j = ReadSummary(dir);
    // Fields are read with at(): a missing or mistyped field is the file's fault, said as such.
    try {
      const auto& r = j.at("rates");
      const auto& a = j.at("arrival_time_s");
      out << io::Format(
                    "| %s | %s | %s | %lld | %s | %s | %.1f | %.1f | %.1f | %.1f | %.1f ± %.1f | %.1f | "
                    "%.1f-%.1f | %.1f |\n",
                    j.at("controller").get<std::string>().c_str(), j.at("safety").get<std::string>().c_str(),
                    j.value("information", std::string()).c_str(),
                    (long long)j.at("uav_missions").get<std::int64_t>(), Pct(r.at("success")).c_str(),
                    Pct(r.at("collision")).c_str(), 100.0 * r.at("uav_uav").at("rate").get<double>(),
                    100.0 * r.at("uav_structure").at("rate").get<double>(),
                    100.0 * r.at("uav_nce").at("rate").get<double>(), 100.0 * r.at("timeout").at("rate").get<double>(),
                    a.at("mean").get<double>(), a.at("std").get<double>(), a.at("median").get<double>(),
                    a.at("p5").get<double>(), a.at("p95").get<double>(), j.at("wall_time_s").get<double>());
    } catch (const nlohmann::json::exception& e) {
      throw io::ConfigError(dir + "/summary.json: field: " + e.what() +
                            " (not a summary.json of `vertiport run`)");
    }
  }
  out << "| *paper: NNO* | none | local sensing | 600 | 79.5 | 20.5 | | | | | 12.3 ± 1.2 | 12.3 | | |\n"
         "| *paper: DREAM* | none | local sensing | 600 | 91.5 | 8.5 | | | | | 11.8 ± 1.1 | 11.8 | | |\n"
         "| *paper: DREAM* | QP | local sensing | 600 | 98.0 | 2.0 | | | | | 15.2 ± 1.5 | 15.2 | | |\n";
  out << SafetyTable(dirs);
  return out.str();
}

}  // namespace

void RegisterReport(CLI::App* root, CommandList* commands) {
  struct Args {
    std::vector<std::string> dirs;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* app = root->add_subcommand("report", "Head-to-head table from `vertiport run` output directories");
  app->add_option("dirs", args->dirs, "run output directories")->required();
  app->add_option("--out", args->out, "also write the table to this Markdown file");
  commands->push_back({app, [args]() {
    const std::string table = Table(args->dirs);
    std::cout << table;
    if (!args->out.empty()) io::WriteFileAtomically(args->out, table);
    return 0;
  }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(90, vp::apps::RegisterReport);
