#pragma once
/// A bench suite file: a base scenario, the controllers (each with a safety mode), how many
/// seeded episodes, and the axes varied one at a time around the base (paper Fig. 7). Every path
/// in it is relative to the suite file. See the README section "Bench" for the format.
///
/// ```yaml
/// scenario: ../scenarios/paper.yaml
/// episodes: 100          # per base cell (Table II)
/// sweep_episodes: 40     # per sweep cell (default: episodes)
/// seed: 1
/// controllers:
///   - {controller: potential, safety: none}
///   - {controller: "dream:../policies/dream.pt", safety: "ipopt,braking_decel=0.5", sweeps: true}
///   - {controller: "ompl:SST", sweep_episodes: 10}
///   - {controller: nno, policies: [../p/nno_s1.pt, ../p/nno_s2.pt, ../p/nno_s3.pt], label: nno-ppo}
/// sweeps:
///   uav.count: [4, 5, 6, 7, 8]
/// points:                # axes set together, flown by the sweep controllers
///   - {uav.count: 8, nce.count: 16, link.latency_ms: 100}
/// ```

#include "base/param_table.h"
#include "core/controller_registry.h"
#include "core/scenario.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace vp::bench {

struct SuiteController {
  std::string controller;           ///< as written (or the entry's `label`): the label of its rows
  std::string safety = "none";      ///< as written
  std::string controller_resolved;  ///< with a file argument resolved against the suite file
  std::string safety_resolved;      ///< a safety YAML file resolved the same way
  bool sweeps = true;               ///< also flies the sweep cells and points
  /// Episodes of this controller's sweep cells when > 0 (an expensive planner may fly fewer);
  /// pairs with it are then compared on the episodes both flew.
  std::int64_t sweep_episodes = 0;
  /// A multi-seed row (`policies: [FILE, ...]`, the training seeds of one recipe): the files as
  /// written and, per run, the controller name with the file resolved ("dream:/abs/a.pt").
  /// Empty for an ordinary row.
  std::vector<std::string> policies;
  std::vector<std::string> runs_resolved;

  bool multi_seed() const { return !runs_resolved.empty(); }
  /// Runs per cell: one per policy file of a multi-seed row, else 1.
  int runs() const { return multi_seed() ? static_cast<int>(runs_resolved.size()) : 1; }
  /// The controller of run `r` (a copy whose controller_resolved names that run's policy).
  SuiteController Run(int r) const;
};

/// One scenario variant: the base, one value of one axis, or a point of several axes.
struct ScenarioVariant {
  std::string axis;   ///< "base", an axis name, or axis names joined by '&'
  std::string value;  ///< "" for the base, the value(s) as written in cells.csv, joined by '&'
  core::ScenarioConfig config;
  std::int64_t episodes = 0;
  bool all_controllers = false;  ///< the base: every controller; otherwise the sweep ones
};

/// The top-level scalar fields of a suite file, each declared once in SuiteParams() (name,
/// bounds, meaning): the reader, its messages and the help text come from that table.
struct SuiteConfig {
  std::string scenario;  ///< the base scenario as written; LoadSuite resolves it (Suite::scenario)
  std::int64_t episodes = 100;       ///< per base cell
  std::int64_t sweep_episodes = 0;   ///< per sweep cell and point; 0: as `episodes`
  std::uint64_t seed = 1;
  std::int64_t block_episodes = 10;  ///< episodes per work unit (what MPI ranks share)
};

/// The table of SuiteConfig's fields, in the order they are read (`vertiport params`).
const std::vector<io::Param<SuiteConfig>>& SuiteParams();

/// A loaded suite: its scalar fields (`scenario` the resolved path of the base scenario,
/// `sweep_episodes` the count the sweep cells fly), controllers and cells.
struct Suite : SuiteConfig {
  std::string file;
  std::vector<SuiteController> controllers;
  std::vector<ScenarioVariant> variants;  ///< base first, then each axis value, then each point
};

/// The runs of a multi-seed row must observe alike: `describe(file)` gives a policy file's network
/// ({encoder, sensing_range_m, ...}, as `vertiport describe-policy --json`); throws
/// io::ConfigError "policies[j]: <key>: value V of 'FILE' differs from W of policies[0] 'FILE0'"
/// for the first file whose encoder or sensing range differs from the first file's.
void CheckRunNetworks(const SuiteController& c,
                      const std::function<nlohmann::json(const std::string& file)>& describe);

/// Reads and checks a suite; throws io::ConfigError "<file>: <field>: <what>". Every cell's
/// scenario is checked as the scenario reader would (bounds, UAVs against pads). Controller
/// names are checked against `registry` (not made: that needs the policy files, see bench).
/// `episodes_override` > 0 replaces both episode counts (the command's --episodes).
Suite LoadSuite(const std::string& path, const core::ControllerRegistry& registry,
                std::int64_t episodes_override = 0);

}  // namespace vp::bench
