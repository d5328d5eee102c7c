#include "apps/bench/scenario_axes.h"

#include "base/config_reader.h"
#include "base/format.h"

#include <cmath>

namespace vp::bench {
namespace {

// Bounds as in core/scenario.cc: counts 1..1000 UAVs and 0..1000 NCEs, a non-negative speed,
// link delays up to 1e6 ms and a loss probability in [0, 1).
ScenarioAxis IntAxis(std::string name, std::string meaning, int lo, int hi, int core::ScenarioConfig::*field) {
  ScenarioAxis a;
  a.name = std::move(name);
  a.meaning = std::move(meaning);
  a.integer = true;
  a.lo = lo;
  a.hi = hi;
  a.set = [field](core::ScenarioConfig* c, double v) { c->*field = static_cast<int>(v); };
  a.get = [field](const core::ScenarioConfig& c) { return double(c.*field); };
  return a;
}

// `field` is a generic lambda returning the field by reference, for const and non-const configs.
template <typename Field>
ScenarioAxis RealAxis(std::string name, std::string meaning, double lo, double hi, bool hi_open,
                      Field field) {
  ScenarioAxis a;
  a.name = std::move(name);
  a.meaning = std::move(meaning);
  a.lo = lo;
  a.hi = hi;
  a.hi_open = hi_open;
  a.set = [field](core::ScenarioConfig* c, double v) { field(*c) = v; };
  a.get = [field](const core::ScenarioConfig& c) { return double(field(c)); };
  return a;
}

}  // namespace

const std::vector<ScenarioAxis>& ScenarioAxes() {
  static const std::vector<ScenarioAxis> axes = {
      IntAxis("uav.count", "number of UAVs (each needs a pad and a region-A point)", 1, 1000,
              &core::ScenarioConfig::num_uavs),
      IntAxis("nce.count", "number of non-cooperative entities", 0, 1000, &core::ScenarioConfig::num_nces),
      RealAxis("nce.speed", "m/s, NCE random-waypoint speed", 0.0, HUGE_VAL, false,
               [](auto& c) -> auto& { return c.nce_speed; }),
      RealAxis("link.latency_ms", "ms, mean one-way delay of the edge link", 0.0, 1e6, false,
               [](auto& c) -> auto& { return c.link.latency_ms; }),
      RealAxis("link.jitter_ms", "ms, spread of the edge link's delay", 0.0, 1e6, false,
               [](auto& c) -> auto& { return c.link.jitter_ms; }),
      RealAxis("link.loss", "probability that an update or a command is lost", 0.0, 1.0, true,
               [](auto& c) -> auto& { return c.link.loss; }),
  };
  return axes;
}

const ScenarioAxis* FindScenarioAxis(const std::string& name) {
  for (const ScenarioAxis& a : ScenarioAxes()) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

void ApplyScenarioAxis(const ScenarioAxis& axis, double value, const std::string& where,
                       core::ScenarioConfig* config) {
  const std::string v = io::Format("%.17g", value);
  if (!std::isfinite(value)) throw io::ConfigError(where + ": value " + v + " must be finite");
  if (axis.integer && value != std::floor(value)) {
    throw io::ConfigError(where + ": value " + v + " must be an integer");
  }
  const bool above = axis.hi_open ? value >= axis.hi : value > axis.hi;
  if (value < axis.lo || above) {
    const std::string hi = axis.hi == HUGE_VAL ? "inf" : io::Format("%g", axis.hi);
    throw io::ConfigError(where + ": value " + v + " must be in [" + io::Format("%g", axis.lo) + ", " +
                          hi + (axis.hi_open ? ")" : "]"));
  }
  axis.set(config, value);
}

std::string FormatAxisValue(const ScenarioAxis& axis, double value) {
  if (axis.integer) return io::Format("%lld", (long long)value);
  return io::Format("%g", value);
}

}  // namespace vp::bench
