#pragma once
/// The scenario fields a bench suite can sweep, in one table: dotted name (as in the scenario
/// YAML: `uav.count` is `uav: {count: ...}`) -> ScenarioConfig field, with the bounds the
/// scenario reader (core/scenario.cc) enforces for that field.

#include "core/scenario.h"

#include <functional>
#include <string>
#include <vector>

namespace vp::bench {

struct ScenarioAxis {
  std::string name;     ///< dotted YAML name, e.g. "link.latency_ms"
  std::string meaning;  ///< one line with the unit, for help and the README
  bool integer = false; ///< the field is an int (counts)
  double lo = 0.0;      ///< smallest allowed value
  double hi = 0.0;      ///< largest allowed value (exclusive when hi_open)
  bool hi_open = false;
  std::function<void(core::ScenarioConfig*, double)> set;
  std::function<double(const core::ScenarioConfig&)> get;
};

/// Every sweepable field, in a fixed order.
const std::vector<ScenarioAxis>& ScenarioAxes();

/// The axis called `name`; null if none.
const ScenarioAxis* FindScenarioAxis(const std::string& name);

/// Sets `axis` to `value` in `config` after checking it against the axis' bounds; throws
/// io::ConfigError "<where>: value <v> <what>" otherwise (where names the file and field).
void ApplyScenarioAxis(const ScenarioAxis& axis, double value, const std::string& where,
                       core::ScenarioConfig* config);

/// The value as written in cells.csv: an integer for count axes, else the shortest %g form.
std::string FormatAxisValue(const ScenarioAxis& axis, double value);

}  // namespace vp::bench
