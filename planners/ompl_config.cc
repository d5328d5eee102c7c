#include "planners/ompl_config.h"

#include "core/base/config_reader.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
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

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

// One settable field of OmplConfig: how its text is read, its bounds (numbers lie in [lo, hi],
// open at an end where `*_open`; hi = inf: no upper bound, lo = -inf: none), unit and meaning.
// `rule` replaces the bound phrase of messages and help where bounds alone do not say it;
// `also` is a cross-field check (an error phrase, or empty).
struct Param {
  enum Kind {
    kReal,    // double, finite
    kInt,     // int (32-bit)
    kInt64,   // std::int64_t
    kSeed,    // std::uint32_t, read as an integer in [0, 2^32)
    kBool,
    kChoice,  // std::string, one of `choices`
  };
  const char* name;
  Kind kind;
  const char* unit;
  double lo, hi;
  bool lo_open, hi_open;
  std::vector<std::string> choices;
  const char* rule;
  const char* doc;
  std::function<json(const OmplConfig&)> get;
  std::function<void(OmplConfig*, const json&)> set;
  std::function<std::string(const OmplConfig&)> also;
};

template <typename T>
Param Field(const char* name, Param::Kind kind, const char* unit, double lo, bool lo_open,
            double hi, bool hi_open, T OmplConfig::*member, const char* doc,
            const char* rule = nullptr) {
  return {name, kind, unit, lo, hi, lo_open, hi_open, {}, rule, doc,
          [member](const OmplConfig& c) { return json(c.*member); },
          [member](OmplConfig* c, const json& v) { c->*member = v.get<T>(); },
          {}};
}

// Reals: (0, inf), [0, inf), [0, 1].
Param Positive(const char* name, const char* unit, double OmplConfig::*m, const char* doc) {
  return Field(name, Param::kReal, unit, 0.0, true, kInf, true, m, doc);
}
Param NonNegative(const char* name, const char* unit, double OmplConfig::*m, const char* doc) {
  return Field(name, Param::kReal, unit, 0.0, false, kInf, true, m, doc);
}
Param Fraction(const char* name, double OmplConfig::*m, const char* doc) {
  return Field(name, Param::kReal, "1", 0.0, false, 1.0, false, m, doc);
}

// The one list of OmplConfig's settable fields (the header's order): the `key=value` suffixes
// of `ompl:<PLANNER>` and `plan-bench --set`, Validate(), the help text and the summary echo.
const std::vector<Param>& Params() {
  using K = Param::Kind;
  static const std::vector<Param> params = [] {
    std::vector<Param> p = {
        {"planner", K::kChoice, "", 0, 0, false, false, KnownOmplPlanners(), nullptr,
         "OMPL control planner",
         [](const OmplConfig& c) { return json(c.planner); },
         [](OmplConfig* c, const json& v) { c->planner = v.get<std::string>(); },
         {}},
        Positive("time_budget_s", "s", &OmplConfig::time_budget_s, "wall-clock budget of one replan"),
        Positive("initial_time_budget_s", "s", &OmplConfig::initial_time_budget_s,
                 "budget of each UAV's pre-flight plan (BeginEpisode)"),
        Field("max_iterations", K::kInt64, "", 0, false, kInf, true, &OmplConfig::max_iterations,
              "iteration cap per plan; with a budget that never expires, plans depend on the seeds "
              "only",
              "must be >= 0 (0 = no cap)"),
        Field("stop_on_first_solution", K::kBool, "", 0, false, 0, false,
              &OmplConfig::stop_on_first_solution,
              "stop at the first exact solution (SST would refine until the budget expires)"),
        Field("ompl_seed", K::kSeed, "", 0, false, 4294967296.0, true, &OmplConfig::ompl_seed,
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
        Field("min_control_steps", K::kInt, "steps", 1, false, kInf, true,
              &OmplConfig::min_control_steps, "shortest constant-control segment"),
        Field("max_control_steps", K::kInt, "steps", -kInf, false, kInf, true,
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
        Field("retry_interval_steps", K::kInt, "steps", 1, false, kInf, true,
              &OmplConfig::retry_interval_steps, "a UAV without a plan retries every N steps"),
        NonNegative("keep_plan_s", "s", &OmplConfig::keep_plan_s,
                    "a plan found in conflict only later than this is still flown while replanning fails"),
        NonNegative("position_gain", "1/s^2", &OmplConfig::position_gain, "feedback on the plan's position"),
        NonNegative("velocity_gain", "1/s", &OmplConfig::velocity_gain, "feedback on the plan's velocity"),
        {"fallback", K::kChoice, "", 0, 0, false, false, {"brake", "potential"},
         "must be 'brake' or 'potential'",
         "without a plan: brake (a = -v/dt clipped) or fly the potential field",
         [](const OmplConfig& c) { return json(c.fallback); },
         [](OmplConfig* c, const json& v) { c->fallback = v.get<std::string>(); },
         {}},
    };
    for (Param& q : p) {
      if (std::string(q.name) == "max_control_steps") {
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

const Param* Find(const std::string& key) {
  for (const Param& p : Params()) {
    if (key == p.name) return &p;
  }
  return nullptr;
}

std::string Join(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : separator) + s;
  return out;
}

// The bounds of `p` for help, e.g. "(0, inf)", "[1, inf)", "RRT | SST".
std::string Bounds(const Param& p) {
  if (p.kind == Param::kBool) return "true | false";
  if (p.kind == Param::kChoice) return Join(p.choices, " | ");
  if (p.kind == Param::kSeed) return "[0, 2^32)";
  if (p.lo == -kInf) return "[min_control_steps, inf)";  // max_control_steps: bound by `also`
  return std::string(p.lo_open ? "(" : "[") + Num(p.lo) + ", " + (p.hi == kInf ? "inf" : Num(p.hi)) +
         (p.hi_open ? ")" : "]");
}

// The phrase of a bound violation, as Validate() has always written it.
std::string Rule(const Param& p) {
  if (p.rule) return p.rule;
  if (p.kind == Param::kChoice) return "is not a known OMPL planner (known: " + KnownOmplPlannersText() + ")";
  if (p.hi == kInf) {
    const std::string op = p.lo_open ? "> " : ">= ";
    return (p.kind == Param::kReal ? "must be a finite number " : "must be ") + op + Num(p.lo);
  }
  return "must be in " + Bounds(p);
}

// The value as messages print it: numbers plain, strings quoted.
std::string ValueText(const json& v) {
  if (v.is_string()) return "'" + v.get<std::string>() + "'";
  if (v.is_number_float()) return Num(v.get<double>());
  return v.dump();
}

// Checks the value of `p` in `config`; throws ConfigError "<field>: value <v> <rule>".
void Check(const Param& p, const OmplConfig& config) {
  const json v = p.get(config);
  bool ok = true;
  switch (p.kind) {
    case Param::kBool:
    case Param::kSeed: break;  // every value of the type is valid
    case Param::kChoice: {
      ok = false;
      for (const std::string& c : p.choices) ok |= v == c;
      break;
    }
    case Param::kReal:
    case Param::kInt:
    case Param::kInt64: {
      const double x = v.get<double>();
      ok = (p.kind != Param::kReal || std::isfinite(x)) && (p.lo_open ? x > p.lo : x >= p.lo) &&
           (p.hi_open ? x < p.hi : x <= p.hi);
      break;
    }
  }
  if (!ok) Fail(p.name, ValueText(v), Rule(p));
  if (p.also) {
    const std::string what = p.also(config);
    if (!what.empty()) Fail(p.name, ValueText(v), what);
  }
}

// Text of a `key=value` suffix to the JSON value of `p`.
json FromText(const Param& p, const std::string& key, const std::string& text) {
  switch (p.kind) {
    case Param::kReal: return ParseDouble(key, text);
    case Param::kInt: {
      const std::int64_t v = ParseInt(key, text);
      if (v < -(1LL << 31) || v >= (1LL << 31)) Fail(key, text, "is out of range");
      return static_cast<int>(v);
    }
    case Param::kInt64: return ParseInt(key, text);
    case Param::kSeed: {
      const std::int64_t v = ParseInt(key, text);
      if (v < 0 || v > 0xFFFFFFFFLL) Fail(key, text, Rule(p));
      return static_cast<std::uint32_t>(v);
    }
    case Param::kBool: return ParseBool(key, text);
    case Param::kChoice: return text;
  }
  Fail(key, "'" + text + "'", "cannot be read");
}

}  // namespace

const std::vector<std::string>& KnownOmplPlanners() {
  static const std::vector<std::string> names = {"RRT", "SST", "KPIECE1", "EST", "PDST"};
  return names;
}

std::string KnownOmplPlannersText() { return Join(KnownOmplPlanners(), ", "); }

void OmplConfig::Validate() const {
  for (const Param& p : Params()) Check(p, *this);
}

void SetOmplConfigField(const std::string& key, const std::string& value, OmplConfig* config) {
  const Param* p = Find(key);
  if (p == nullptr) {
    std::vector<std::string> known;
    for (const Param& q : Params()) known.push_back(q.name);
    throw ConfigError("ompl option '" + key + "' is unknown (known: " + Join(known, ", ") + ")");
  }
  p->set(config, FromText(*p, key, value));
}

nlohmann::json OmplParamsJson(const OmplConfig& config) {
  json j = json::object();
  for (const Param& p : Params()) j[p.name] = p.get(config);
  return j;
}

std::string OmplParamsHelp() {
  const OmplConfig defaults;
  std::ostringstream s;
  s << "ompl:<PLANNER>[,key=value...] keys:\n";
  for (const Param& p : Params()) {
    s << "  " << p.name << (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) << " in "
      << Bounds(p) << ", default " << p.get(defaults).dump() << ": " << p.doc << "\n";
  }
  return s.str();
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
