#include "planners/ompl_config.h"

#include "core/base/config_reader.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace vp::planners {
namespace {

using io::ConfigError;

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void Fail(const std::string& field, const std::string& value, const std::string& what) {
  throw ConfigError(field + ": value " + value + " " + what);
}

void Positive(const char* field, double v) {
  if (!(std::isfinite(v) && v > 0.0)) Fail(field, Num(v), "must be a finite number > 0");
}
void NonNegative(const char* field, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) Fail(field, Num(v), "must be a finite number >= 0");
}
void Fraction(const char* field, double v) {
  if (!(std::isfinite(v) && v >= 0.0 && v <= 1.0)) Fail(field, Num(v), "must be in [0, 1]");
}

double ParseDouble(const std::string& key, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0) Fail(key, "'" + text + "'", "is not a number");
  return v;
}

std::int64_t ParseInt(const std::string& key, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0) Fail(key, "'" + text + "'", "is not an integer");
  return v;
}

bool ParseBool(const std::string& key, const std::string& text) {
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  Fail(key, "'" + text + "'", "is not a boolean (true/false)");
}

using Setter = std::function<void(const std::string& key, const std::string& text, OmplConfig*)>;

// The one list of settable fields (command-line suffix "key=value").
const std::map<std::string, Setter>& Setters() {
  auto d = [](double OmplConfig::*m) {
    return Setter([m](const std::string& k, const std::string& t, OmplConfig* c) { c->*m = ParseDouble(k, t); });
  };
  auto i = [](int OmplConfig::*m) {
    return Setter([m](const std::string& k, const std::string& t, OmplConfig* c) {
      const std::int64_t v = ParseInt(k, t);
      if (v < -(1LL << 31) || v >= (1LL << 31)) Fail(k, t, "is out of range");
      c->*m = static_cast<int>(v);
    });
  };
  static const std::map<std::string, Setter> setters = {
      {"planner", [](const std::string&, const std::string& t, OmplConfig* c) { c->planner = t; }},
      {"time_budget_s", d(&OmplConfig::time_budget_s)},
      {"initial_time_budget_s", d(&OmplConfig::initial_time_budget_s)},
      {"max_iterations",
       [](const std::string& k, const std::string& t, OmplConfig* c) { c->max_iterations = ParseInt(k, t); }},
      {"stop_on_first_solution",
       [](const std::string& k, const std::string& t, OmplConfig* c) { c->stop_on_first_solution = ParseBool(k, t); }},
      {"ompl_seed",
       [](const std::string& k, const std::string& t, OmplConfig* c) {
         const std::int64_t v = ParseInt(k, t);
         if (v < 0 || v > 0xFFFFFFFFLL) Fail(k, t, "must be in [0, 2^32)");
         c->ompl_seed = static_cast<std::uint32_t>(v);
       }},
      {"safety_margin", d(&OmplConfig::safety_margin)},
      {"uav_margin", d(&OmplConfig::uav_margin)},
      {"nce_margin", d(&OmplConfig::nce_margin)},
      {"margin_ramp_s", d(&OmplConfig::margin_ramp_s)},
      {"nce_inflation_rate", d(&OmplConfig::nce_inflation_rate)},
      {"nce_inflation_max", d(&OmplConfig::nce_inflation_max)},
      {"plan_horizon_s", d(&OmplConfig::plan_horizon_s)},
      {"min_control_steps", i(&OmplConfig::min_control_steps)},
      {"max_control_steps", i(&OmplConfig::max_control_steps)},
      {"goal_bias", d(&OmplConfig::goal_bias)},
      {"guide_fraction", d(&OmplConfig::guide_fraction)},
      {"route_sample_fraction", d(&OmplConfig::route_sample_fraction)},
      {"velocity_weight", d(&OmplConfig::velocity_weight)},
      {"sst_selection_radius", d(&OmplConfig::sst_selection_radius)},
      {"sst_pruning_radius", d(&OmplConfig::sst_pruning_radius)},
      {"approach_radius", d(&OmplConfig::approach_radius)},
      {"cruise_speed", d(&OmplConfig::cruise_speed)},
      {"nce_violation_tolerance", d(&OmplConfig::nce_violation_tolerance)},
      {"deviation_tolerance", d(&OmplConfig::deviation_tolerance)},
      {"recheck_margin_scale", d(&OmplConfig::recheck_margin_scale)},
      {"retry_interval_steps", i(&OmplConfig::retry_interval_steps)},
      {"keep_plan_s", d(&OmplConfig::keep_plan_s)},
      {"position_gain", d(&OmplConfig::position_gain)},
      {"velocity_gain", d(&OmplConfig::velocity_gain)},
      {"fallback", [](const std::string&, const std::string& t, OmplConfig* c) { c->fallback = t; }},
  };
  return setters;
}

}  // namespace

const std::vector<std::string>& KnownOmplPlanners() {
  static const std::vector<std::string> names = {"RRT", "SST", "KPIECE1", "EST", "PDST"};
  return names;
}

std::string KnownOmplPlannersText() {
  std::string out;
  for (const std::string& n : KnownOmplPlanners()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void OmplConfig::Validate() const {
  bool known = false;
  for (const std::string& n : KnownOmplPlanners()) known |= n == planner;
  if (!known) Fail("planner", "'" + planner + "'", "is not a known OMPL planner (known: " + KnownOmplPlannersText() + ")");
  Positive("time_budget_s", time_budget_s);
  Positive("initial_time_budget_s", initial_time_budget_s);
  if (max_iterations < 0) Fail("max_iterations", std::to_string(max_iterations), "must be >= 0 (0 = no cap)");
  NonNegative("safety_margin", safety_margin);
  NonNegative("uav_margin", uav_margin);
  NonNegative("nce_margin", nce_margin);
  NonNegative("margin_ramp_s", margin_ramp_s);
  NonNegative("nce_inflation_rate", nce_inflation_rate);
  NonNegative("nce_inflation_max", nce_inflation_max);
  Positive("plan_horizon_s", plan_horizon_s);
  if (min_control_steps < 1) Fail("min_control_steps", std::to_string(min_control_steps), "must be >= 1");
  if (max_control_steps < min_control_steps) {
    Fail("max_control_steps", std::to_string(max_control_steps),
         "must be >= min_control_steps (" + std::to_string(min_control_steps) + ")");
  }
  Fraction("goal_bias", goal_bias);
  Fraction("guide_fraction", guide_fraction);
  Fraction("route_sample_fraction", route_sample_fraction);
  Positive("velocity_weight", velocity_weight);
  Positive("sst_selection_radius", sst_selection_radius);
  Positive("sst_pruning_radius", sst_pruning_radius);
  Positive("approach_radius", approach_radius);
  Positive("cruise_speed", cruise_speed);
  Positive("nce_violation_tolerance", nce_violation_tolerance);
  Positive("deviation_tolerance", deviation_tolerance);
  Fraction("recheck_margin_scale", recheck_margin_scale);
  if (retry_interval_steps < 1) Fail("retry_interval_steps", std::to_string(retry_interval_steps), "must be >= 1");
  NonNegative("keep_plan_s", keep_plan_s);
  NonNegative("position_gain", position_gain);
  NonNegative("velocity_gain", velocity_gain);
  if (fallback != "brake" && fallback != "potential") {
    Fail("fallback", "'" + fallback + "'", "must be 'brake' or 'potential'");
  }
}

void SetOmplConfigField(const std::string& key, const std::string& value, OmplConfig* config) {
  const auto& setters = Setters();
  const auto it = setters.find(key);
  if (it == setters.end()) {
    std::string known;
    for (const auto& kv : setters) known += (known.empty() ? "" : ", ") + kv.first;
    throw ConfigError("ompl option '" + key + "' is unknown (known: " + known + ")");
  }
  it->second(key, value, config);
}

OmplConfig ParseOmplControllerName(const std::string& name) {
  const std::string prefix = "ompl:";
  if (name.compare(0, prefix.size(), prefix) != 0) {
    throw ConfigError("controller '" + name + "' is not an OMPL controller (expected ompl:<" +
                      KnownOmplPlannersText() + ">)");
  }
  OmplConfig config;
  std::stringstream parts(name.substr(prefix.size()));
  std::string part;
  std::getline(parts, part, ',');
  config.planner = part;
  bool known = false;
  for (const std::string& n : KnownOmplPlanners()) known |= n == part;
  if (!known) {
    throw ConfigError("--controller: unknown OMPL planner '" + part + "' in '" + name +
                      "' (known: " + KnownOmplPlannersText() + ")");
  }
  std::set<std::string> given;
  while (std::getline(parts, part, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) {
      throw ConfigError("--controller: option '" + part + "' in '" + name + "' is not key=value");
    }
    // Repeated options would silently keep only one value.
    if (!given.insert(part.substr(0, eq)).second) {
      throw ConfigError("--controller: " + part.substr(0, eq) + ": option given twice in '" + name + "'");
    }
    SetOmplConfigField(part.substr(0, eq), part.substr(eq + 1), &config);
  }
  config.Validate();
  return config;
}

}  // namespace vp::planners
