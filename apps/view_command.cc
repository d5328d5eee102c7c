// `vertiport view`: one self-contained HTML file (no server, no network) with the head-to-head
// table and figures of several `vertiport run` directories and a 3D replay of their recorded
// episodes. The page's script is the bundle built from apps/web/ (esbuild, at build time when
// npm is available); this command only gathers the data and inlines both into the page.
//
// Size policy: a replay is embedded as compact arrays (positions rounded to 0.1 mm), each
// episode in its own <script type="application/json"> block that the page parses only when
// the episode is opened. Episodes are embedded in priority order until --max-replay-mb is
// reached; the ones left out are named on stdout and in the page.

#include "apps/command.h"
#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "core/run_directory.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

namespace vp::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ViewArgs {
  std::vector<std::string> dirs;
  std::string out;
  std::string viewer;             // path of viewer.js; empty: next to the binary
  std::string replays = "failures";  // failures | all | none | comma-separated episode indices
  double max_replay_mb = 64.0;
  std::string title = "vertiport runs";
};

std::string ReadWholeFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::ConfigError(path + ": cannot open (" + what + ")");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Where the bundle is looked for when --viewer is not given: beside the binary (the build tree,
// build/apps/web/viewer.js) or in the installed share folder.
std::vector<fs::path> DefaultViewerPaths() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path dir = exe.parent_path();
  return {dir / "web" / "viewer.js", dir.parent_path() / "share" / "vertiport" / "web" / "viewer.js"};
}

std::string LoadViewer(const std::string& option) {
  std::vector<fs::path> candidates;
  if (!option.empty()) {
    candidates.push_back(option);
  } else {
    candidates = DefaultViewerPaths();
  }
  for (const fs::path& p : candidates) {
    if (!fs::is_regular_file(p)) continue;
    std::string js = ReadWholeFile(p.string(), "viewer bundle");
    // The bundle goes inside <script>; esbuild escapes "</script" in strings, check anyway.
    std::string lower = js;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    if (lower.find("</script") != std::string::npos) {
      throw io::ConfigError(p.string() + ": contains \"</script\" and cannot be inlined");
    }
    return js;
  }
  if (!option.empty()) throw io::ConfigError(option + ": --viewer: no such file");
  std::string tried;
  for (const fs::path& p : candidates) tried += (tried.empty() ? "" : ", ") + p.string();
  throw io::ConfigError("--viewer: viewer bundle not found (looked at " + tried +
                        "); build it with npm installed (cmake builds apps/web when npm is found) "
                        "or pass --viewer FILE");
}

// episodes.csv as arrays [episode, uav, mission, outcome, partner, arrival_s|null, boundary_exits,
// min_clearance_m, reward] (the header names the columns for the page).
json EpisodesJson(const std::string& dir) {
  json rows = json::array();
  for (const core::EpisodeRow& r : core::ReadEpisodesCsv(dir)) {
    rows.push_back({r.episode, r.uav, r.mission, r.outcome, r.collision_partner,
                    r.arrival_time_s ? json(*r.arrival_time_s) : json(nullptr), r.boundary_exits,
                    r.min_clearance_m, r.reward});
  }
  return rows;
}

double Round4(double x) { return std::round(x * 1e4) / 1e4; }

void AppendVec(const json& v, const std::string& where, json* flat) {
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number()) {
    throw io::ConfigError(where + ": not a 3-vector of numbers");
  }
  for (int k = 0; k < 3; ++k) flat->push_back(Round4(v[k].get<double>()));
}

bool Differs(const json& a, const json& b) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(a[k].get<double>() - b[k].get<double>()) > 1e-9) return true;
  }
  return false;
}

// One trajectory JSONL (SPEC section 7) as the page's compact episode: the header as written,
// `uav_p`/`nce_p` flat per record (x, y, z per entity, 0.1 mm), the status changes, every event,
// the steps at which the applied acceleration differs from the command (limits clipped it) and
// the safety layer's interventions: [t, uav, fallback 0|1, path, |a_cmd - a_nominal| m/s^2]
// for every UAV record with a "safety" object (the layer changed the inner controller's command).
json CompactEpisode(const std::string& path) {
  json header;
  json uav_p = json::array(), nce_p = json::array(), statuses = json::array(), events = json::array(),
       clipped = json::array(), interventions = json::array();
  std::vector<std::string> last_status;
  std::size_t n_uav = 0, n_nce = 0, records = 0;
  auto on_header = [&](const json& r) {
    header = r;
    n_uav = r["missions"].size();
    last_status.assign(n_uav, "active");
  };
  auto on_record = [&](const json& r, const std::string& where) {
    const json& uavs = r.at("uavs");
    const json& nces = r.at("nces");
    if (uavs.size() != n_uav) {
      throw io::ConfigError(where + ": uavs: " + std::to_string(uavs.size()) + " UAVs, the header has " +
                            std::to_string(n_uav));
    }
    if (records == 0) n_nce = nces.size();
    if (nces.size() != n_nce) throw io::ConfigError(where + ": nces: count changes within the episode");
    const long long t = r.at("t").get<long long>();
    ++records;
    for (std::size_t i = 0; i < n_uav; ++i) {
      const json& u = uavs[i];
      AppendVec(u.at("p"), where + ": uavs[" + std::to_string(i) + "].p", &uav_p);
      const std::string s = u.at("status").get<std::string>();
      if (s != last_status[i]) {
        statuses.push_back({t, i, s});
        last_status[i] = s;
      }
      if (u.contains("a") && u.contains("a_cmd") && Differs(u["a"], u["a_cmd"])) clipped.push_back({t, i});
      if (u.contains("safety")) {
        const std::string at = where + ": uavs[" + std::to_string(i) + "].safety";
        const json& sf = u["safety"];
        if (!sf.is_object() || !sf.contains("path") || !sf["path"].is_string() || !sf.contains("fallback") ||
            !sf["fallback"].is_boolean() || !sf.contains("a_nominal")) {
          throw io::ConfigError(at + ": expected {\"a_nominal\": [x, y, z], \"path\": string, \"fallback\": bool}");
        }
        json checked;  // both vectors validated; the change from the unrounded values
        AppendVec(sf["a_nominal"], at + ".a_nominal", &checked);
        AppendVec(u.at("a_cmd"), where + ": uavs[" + std::to_string(i) + "].a_cmd", &checked);
        const json &nominal = sf["a_nominal"], &command = u["a_cmd"];
        const double change = std::hypot(command[0].get<double>() - nominal[0].get<double>(),
                                         command[1].get<double>() - nominal[1].get<double>(),
                                         command[2].get<double>() - nominal[2].get<double>());
        interventions.push_back({t, i, sf["fallback"].get<bool>() ? 1 : 0, sf["path"], Round4(change)});
      }
    }
    for (std::size_t k = 0; k < n_nce; ++k) {
      AppendVec(nces[k].at("p"), where + ": nces[" + std::to_string(k) + "].p", &nce_p);
    }
    for (const json& e : r.at("events")) {
      events.push_back({t, e.at("type"), e.at("uav"), e.contains("with") ? e["with"] : json(nullptr)});
    }
  };
  core::ReadTrajectoryFile(path, on_header, on_record);
  return {{"header", header}, {"records", records}, {"n_uav", n_uav}, {"n_nce", n_nce},
          {"uav_p", uav_p},   {"nce_p", nce_p},     {"status", statuses}, {"events", events},
          {"clipped", clipped}, {"interventions", interventions}};
}

// Episode indices with a failed mission (anything but success, or a boundary exit) in any run.
std::set<long long> FailureEpisodes(const json& runs) {
  std::set<long long> out;
  for (const json& run : runs) {
    for (const json& m : run["missions"]) {
      if (m[3].get<std::string>() != "success" || m[6].get<int>() > 0) out.insert(m[0].get<long long>());
    }
  }
  return out;
}

std::vector<long long> ParseEpisodeList(const std::string& text) {
  std::vector<long long> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      const long long e = std::stoll(item, &used);
      if (used != item.size() || e < 0) throw std::invalid_argument(item);
      out.push_back(e);
    } catch (const std::exception&) {
      throw io::ConfigError("--replays: value `" + text +
                            "`: expected failures, all, none or episode indices like 0,17");
    }
  }
  return out;
}

// JSON inside <script>: "</" would end the block early; "<\/" is the same JSON string.
std::string ScriptSafe(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 16);
  for (std::size_t i = 0; i < s.size(); ++i) {
    out += s[i];
    if (s[i] == '<' && i + 1 < s.size() && s[i + 1] == '/') out += '\\';
  }
  return out;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

int View(const ViewArgs& args) {
  if (!(args.max_replay_mb >= 0)) throw io::ConfigError("--max-replay-mb: must be >= 0");
  const std::string viewer = LoadViewer(args.viewer);
  {
    const fs::path parent = fs::absolute(args.out).parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec)) {
      throw io::ConfigError(args.out + ": --out: directory " + parent.string() + " does not exist");
    }
  }

  json runs = json::array();
  std::vector<std::map<long long, std::string>> recorded;
  for (const std::string& dir : args.dirs) {
    json run;
    run["dir"] = dir;
    run["summary"] = core::ReadSummaryFile(dir);
    run["missions"] = EpisodesJson(dir);
    recorded.push_back(core::RecordedEpisodes(dir));
    json rec = json::array();
    for (const auto& [e, file] : recorded.back()) rec.push_back(e);
    run["recorded"] = rec;
    runs.push_back(run);
  }

  // Which episodes to embed, in priority order; each one for every run that recorded it, so
  // that the page can fly it side by side.
  std::vector<long long> wanted;
  if (args.replays == "all" || args.replays == "failures") {
    std::set<long long> any;
    for (const auto& r : recorded) {
      for (const auto& [e, file] : r) any.insert(e);
    }
    if (args.replays == "all") {
      wanted.assign(any.begin(), any.end());
    } else {
      if (!any.empty()) wanted.push_back(*any.begin());  // one episode even if nothing failed
      for (long long e : FailureEpisodes(runs)) {
        if (any.count(e) && e != *any.begin()) wanted.push_back(e);
      }
    }
  } else if (args.replays != "none") {
    wanted = ParseEpisodeList(args.replays);
  }

  const double budget = args.max_replay_mb * 1024.0 * 1024.0;
  double used = 0;
  std::ostringstream blocks;
  std::vector<std::string> left_out;
  int embedded = 0;
  for (long long e : wanted) {
    std::vector<std::pair<std::size_t, std::string>> texts;
    double size = 0;
    for (std::size_t r = 0; r < recorded.size(); ++r) {
      auto it = recorded[r].find(e);
      if (it == recorded[r].end()) continue;
      json ep = CompactEpisode(it->second);
      ep["run"] = r;
      ep["episode"] = e;
      ep["file"] = it->second;
      texts.emplace_back(r, ScriptSafe(ep.dump()));
      size += texts.back().second.size();
    }
    if (texts.empty()) {
      if (args.replays != "failures") {
        throw io::ConfigError("--replays: episode " + std::to_string(e) + " is recorded in none of the directories");
      }
      continue;
    }
    if (used + size > budget) {
      for (const auto& t : texts) left_out.push_back(std::to_string(t.first) + ":" + std::to_string(e));
      continue;
    }
    used += size;
    for (const auto& [r, text] : texts) {
      runs[r]["embedded"].push_back(e);
      blocks << "<script type=\"application/json\" class=\"vp-episode\" data-run=\"" << r
             << "\" data-episode=\"" << e << "\">" << text << "</script>\n";
      ++embedded;
    }
  }
  for (json& run : runs) {
    if (!run.contains("embedded")) run["embedded"] = json::array();
  }

  json data;
  data["title"] = args.title;
  data["generator"] = "vertiport view";
  data["runs"] = runs;
  data["replay_budget_mb"] = args.max_replay_mb;
  data["left_out"] = left_out;  // "run:episode" of recorded episodes not embedded (size limit)

  std::ostringstream html;
  html << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       << "<title>" << HtmlEscape(args.title) << "</title></head>\n<body>\n"
       << "<script type=\"application/json\" id=\"vp-data\">" << ScriptSafe(data.dump()) << "</script>\n"
       << blocks.str() << "<script>\n" << viewer << "\n</script>\n</body></html>\n";
  const std::string page = html.str();
  io::WriteFileAtomically(args.out, page);

  std::printf("wrote %s (%.1f MB): %zu runs, %d episode replays embedded (%.1f MB of the %.0f MB budget)\n",
              args.out.c_str(), page.size() / 1048576.0, args.dirs.size(), embedded, used / 1048576.0,
              args.max_replay_mb);
  if (!left_out.empty()) {
    std::string list;
    for (std::size_t i = 0; i < left_out.size() && i < 20; ++i) list += (i ? " " : "") + left_out[i];
    std::printf("view: %zu recorded episode replays left out (over --max-replay-mb %.0f), run:episode %s%s\n",
                left_out.size(), args.max_replay_mb, list.c_str(), left_out.size() > 20 ? " ..." : "");
  }
  return 0;
}

}  // namespace

void RegisterView(CLI::App* root, CommandList* commands) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* app = root->add_subcommand(
      "view", "Self-contained HTML report: head-to-head table, figures and 3D replays of `run` directories");
  app->add_option("dirs", args->dirs, "run output directories (replays need `run --record`)")->required();
  app->add_option("--out", args->out, "HTML file to write")->required();
  app->add_option("--viewer", args->viewer,
                  "viewer bundle (default: web/viewer.js beside the binary, then ../share/vertiport/web/)");
  app->add_option("--replays", args->replays,
                  "episodes to embed: failures (any run's failed episodes plus the first), all, none, or 0,17,...")
      ->capture_default_str();
  app->add_option("--max-replay-mb", args->max_replay_mb,
                  "size budget of the embedded replays; episodes past it are left out and named")
      ->capture_default_str();
  app->add_option("--title", args->title, "page title")->capture_default_str();
  commands->push_back({app, [args]() { return View(*args); }});
}

}  // namespace vp::apps

VP_REGISTER_COMMAND(95, vp::apps::RegisterView);
