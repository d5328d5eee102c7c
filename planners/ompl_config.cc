#include "planners/ompl_config.h"

#include "base/param_table.h"

#include <nlohmann/json.hpp>

#include <set>
#include <sstream>

namespace vp::planners {
namespace {

using io::ConfigError;
using io::kNoBound;
using nlohmann::json;
using K = io::ParamKind;
using Param = io::Param<OmplConfig>;

// Reals: (0, inf), [0, inf), [0, 1]. OMPL's messages have always said "a finite number" here.
Param Positive(const char* name, const char* unit, double OmplConfig::*m, const char* doc) {
  return io::Field(name, K::kReal, unit, 0.0, true, kNoBound, true, m, doc,
                   "must be a finite number > 0");
}
Param NonNegative(const char* name, const char* unit, double OmplConfig::*m, const char* doc) {
  return io::Field(name, K::kReal, unit, 0.0, false, kNoBound, true, m, doc,
                   "must be a finite number >= 0");
}
Param Fraction(const char* name, double OmplConfig::*m, const char* doc) {
  return io::Field(name, K::kReal, "1", 0.0, false, 1.0, false, m, doc);
}

// The one list of OmplConfig's settable fields (the header's order): the `key=value` suffixes
// of `ompl:<PLANNER>` and `plan-bench --set`, Validate(), the help text and the summary echo.
const std::vector<Param>& Params() {
  static const std::vector<Param> params = [] {
    std::vector<Param> p = {
        io::Choice<OmplConfig>(
            "planner", KnownOmplPlanners(), "OMPL control planner",
            [](const OmplConfig& c) { return json(c.planner); },
            [](OmplConfig* c, const json& v) { c->planner = v.get<std::string>(); },
            "is not a known OMPL planner (known: " + KnownOmplPlannersText() + ")"),
        Positive("time_budget_s", "s", &OmplConfig::time_budget_s, "wall-clock budget of one replan"),
        Positive("initial_time_budget_s", "s", &OmplConfig::initial_time_budget_s,
                 "budget of each UAV's pre-flight plan (BeginEpisode)"),
        io::Field("max_iterations", K::kInt64, "", 0, false, kNoBound, true, &OmplConfig::max_iterations,
                  "iteration cap per plan; with a budget that never expires, plans depend on the "
                  "seeds only",
                  "must be >= 0 (0 = no cap)"),
        io::Field("stop_on_first_solution", K::kBool, "", 0, false, 0, false,
                  &OmplConfig::stop_on_first_solution,
                  "stop at the first exact solution (SST would refine until the budget expires)"),
        io::Field("ompl_seed", K::kSeed32, "", 0, false, 4294967296.0, true, &OmplConfig::ompl_seed,
                  "process-wide OMPL seed, set once", "must be in [0, 2^32)"),
        NonNegative("safety_margin", "m", &OmplConfig::safety_margin,
                    "added to r + delta around the structure"),
        NonNegative("uav_margin", "m", &OmplConfig::uav_margin, "added to 2 r + delta between UAVs"),
        NonNegative("nce_margin", "m", &OmplConfig::nce_margin, "added to r + r_nce + delta around NCEs"),
        NonNegative("margin_ramp_s", "s", &OmplConfig::margin_ramp_s,
                    "a plan starting inside a margin grows its margins from 0 over this time"),
        NonNegative("nce_inflation_rate", "m/s", &OmplConfig::nce_inflation_rate,
                    "NCE prediction radius growth with prediction time"),
        NonNegative("nce_inflation_max", "m", &OmplConfig::nce_inflation_max, "cap of that growth"),
        Positive("plan_horizon_s", "s", &OmplConfig::plan_horizon_s,
                 "longest plan (also capped by the episode end)"),
        io::Field("min_control_steps", K::kInt, "steps", 1, false, kNoBound, true,
                  &OmplConfig::min_control_steps, "shortest constant-control segment"),
        io::Field("max_control_steps", K::kInt, "steps", -kNoBound, false, kNoBound, true,
                  &OmplConfig::max_control_steps, "longest constant-control segment"),
        Fraction("goal_bias", &OmplConfig::goal_bias, "share of samples drawn from the goal region"),
        Fraction("guide_fraction", &OmplConfig::guide_fraction,
                 "share of sampled controls that follow the route guide"),
        Fraction("route_sample_fraction", &OmplConfig::route_sample_fraction,
                 "share of sampled states drawn around the route rather than uniformly"),
        Positive("velocity_weight", "s", &OmplConfig::velocity_weight,
                 "weight of velocity in the state distance"),
        Positive("sst_selection_radius", "", &OmplConfig::sst_selection_radius,
                 "SST's BestNear radius in the state distance"),
        Positive("sst_pruning_radius", "", &OmplConfig::sst_pruning_radius, "SST's witness radius"),
        Positive("approach_radius", "m", &OmplConfig::approach_radius,
                 "from the spine axis of the side approach to covered pads"),
        Positive("cruise_speed", "m/s", &OmplConfig::cruise_speed, "speed of the route guide"),
        Positive("nce_violation_tolerance", "m", &OmplConfig::nce_violation_tolerance,
                 "re-predict an NCE that deviates more from its prediction"),
        Positive("deviation_tolerance", "m", &OmplConfig::deviation_tolerance,
                 "replan when the UAV is this far from its plan"),
        Fraction("recheck_margin_scale", &OmplConfig::recheck_margin_scale,
                 "committed plans are re-checked every step with this share of the margins"),
        io::Field("retry_interval_steps", K::kInt, "steps", 1, false, kNoBound, true,
                  &OmplConfig::retry_interval_steps, "a UAV without a plan retries every N steps"),
        NonNegative("keep_plan_s", "s", &OmplConfig::keep_plan_s,
                    "a plan found in conflict only later than this is still flown while replanning fails"),
        NonNegative("position_gain", "1/s^2", &OmplConfig::position_gain, "feedback on the plan's position"),
        NonNegative("velocity_gain", "1/s", &OmplConfig::velocity_gain, "feedback on the plan's velocity"),
        io::EnumChoice<OmplConfig, OmplFallback>(
            "fallback", {{"brake", OmplFallback::kBrake}, {"potential", OmplFallback::kPotential}},
            &OmplConfig::fallback, "without a plan: brake (a = -v/dt clipped) or fly the potential field",
            "must be 'brake' or 'potential'"),
    };
    for (Param& q : p) {
      if (std::string(q.name) == "max_control_steps") {
        q.bounds = "[min_control_steps, inf)";
        q.also = [](const OmplConfig& c) {
          return c.max_control_steps < c.min_control_steps
                     ? "must be >= min_control_steps (" + std::to_string(c.min_control_steps) + ")"
                     : std::string();
        };
      }
    }
    return p;
  }();
  return params;
}

}  // namespace

const std::vector<std::string>& KnownOmplPlanners() {
  static const std::vector<std::string> names = {"RRT", "SST", "KPIECE1", "EST", "PDST"};
  return names;
}

std::string KnownOmplPlannersText() { return io::JoinText(KnownOmplPlanners(), ", "); }

void OmplConfig::Validate() const { io::CheckParams(Params(), *this); }

void SetOmplConfigField(const std::string& key, const std::string& value, OmplConfig* config) {
  const Param* p = io::FindParam(Params(), key);
  if (p == nullptr) {
    throw ConfigError("ompl option '" + key + "' is unknown (known: " +
                      io::JoinText(io::ParamNames(Params()), ", ") + ")");
  }
  p->set(config, io::ParamFromText(*p, key, value));
}

nlohmann::json OmplParamsJson(const OmplConfig& config) { return io::ParamsJson(Params(), config); }

std::string OmplParamsMarkdown() { return io::ParamsMarkdown(Params(), {{"default", OmplConfig()}}); }

std::string OmplParamsHelp() {
  return "ompl:<PLANNER>[,key=value...] keys:\n" + io::ParamsHelp(Params(), OmplConfig());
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
