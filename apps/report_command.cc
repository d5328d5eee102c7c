// `vertiport report`: the head-to-head table (paper Table II / Fig. 6 layout) from the
// summary.json of several `vertiport run` directories, with the paper's rows for reference.

#include "apps/command.h"
#include "core/base/atomic_file.h"
#include "core/base/config_reader.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace vp::apps {
namespace {

nlohmann::json ReadSummary(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path + ": cannot open (not a `vertiport run` output directory?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw io::ConfigError(path + ": malformed JSON (" + e.what() + ")");
  }
}

std::string Pct(const nlohmann::json& rate) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.1f [%.1f, %.1f]", 100.0 * rate["rate"].get<double>(),
                100.0 * rate["ci95"][0].get<double>(), 100.0 * rate["ci95"][1].get<double>());
  return buf;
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
    const nlohmann::json& s = j["safety_stats"];
    const nlohmann::json& p = s["paths"];
    const double n = std::max<double>(1.0, s["uav_steps"].get<double>());
    auto pct = [&](const char* path) { return 100.0 * p.value(path, 0.0) / n; };
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%lld | %.2f | %.2f | %.3f | %.2f | %lld | %.4f / %.4f / %.2f |\n",
                  (long long)s["uav_steps"].get<std::int64_t>(), pct("nominal_safe"),
                  pct("analytic"), pct("ipopt"), pct("certified_infeasible"),
                  (long long)s["fallbacks"].get<std::int64_t>(),
                  s["latency_ms"]["p50"].get<double>(), s["latency_ms"]["p99"].get<double>(),
                  s["latency_ms"]["max"].get<double>());
    out << "| " << j["controller"].get<std::string>() << " | " << j["safety"].get<std::string>()
        << " | " << buf;
  }
  return out.str();
}

std::string Table(const std::vector<std::string>& dirs) {
  std::ostringstream out;
  out << "| controller | safety | information | missions | success % [95 % CI] | collision % | uav-uav | "
         "uav-structure | uav-nce | timeout % | arrival s (mean ± std) | median | p5-p95 | "
         "wall s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char buf[512];
  for (const std::string& dir : dirs) {
    const nlohmann::json j = ReadSummary(dir);
    const auto& r = j["rates"];
    const auto& a = j["arrival_time_s"];
    std::snprintf(buf, sizeof(buf),
                  "| %lld | %s | %s | %.1f | %.1f | %.1f | %.1f | %.1f ± %.1f | %.1f | "
                  "%.1f-%.1f | %.1f |\n",
                  (long long)j["uav_missions"].get<std::int64_t>(), Pct(r["success"]).c_str(),
                  Pct(r["collision"]).c_str(), 100.0 * r["uav_uav"]["rate"].get<double>(),
                  100.0 * r["uav_structure"]["rate"].get<double>(),
                  100.0 * r["uav_nce"]["rate"].get<double>(), 100.0 * r["timeout"]["rate"].get<double>(),
                  a["mean"].get<double>(), a["std"].get<double>(), a["median"].get<double>(),
                  a["p5"].get<double>(), a["p95"].get<double>(), j["wall_time_s"].get<double>());
    // Names and the information text can be long: outside the fixed-size buffer.
    out << "| " << j["controller"].get<std::string>() << " | " << j["safety"].get<std::string>()
        << " | " << j.value("information", std::string()) << " " << buf;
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
