#include "planners/safety/safety_spec.h"

#include "core/base/config_reader.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

namespace vp::safety {
namespace {

using io::ConfigError;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// One settable field. `kind` decides how text is read; numbers must lie in [lo, hi] (open at
// an end where `*_open`), choices in `choices`.
struct Param {
  enum Kind { kReal, kInt, kBool, kChoice, kRange };
  const char* name;
  Kind kind;
  const char* unit;
  double lo, hi;
  bool lo_open, hi_open;
  std::vector<std::string> choices;  // kChoice
  const char* doc;
  // Read and write the field as JSON (numbers, bools, strings; kRange: number or "controller").
  std::function<nlohmann::json(const SafetyConfig&)> get;
  std::function<void(SafetyConfig*, const nlohmann::json&)> set;
};

template <typename T>
Param Number(const char* name, Param::Kind kind, const char* unit, double lo, bool lo_open,
             double hi, bool hi_open, T* (*field)(SafetyConfig*), const char* doc) {
  return {name, kind, unit, lo, hi, lo_open, hi_open, {}, doc,
          [field](const SafetyConfig& c) { return nlohmann::json(*field(const_cast<SafetyConfig*>(&c))); },
          [field](SafetyConfig* c, const nlohmann::json& v) { *field(c) = v.get<T>(); }};
}

// The one list of the layer's parameters.
const std::vector<Param>& Params() {
  using K = Param::Kind;
  static const std::vector<Param> params = {
      {"sensing_range", K::kRange, "m", 0.0, kInf, true, false, {},
       "entities within this surface distance are known to the layer; 'controller': the wrapped "
       "controller's range, 'inf': the whole airspace",
       [](const SafetyConfig& c) {
         if (!c.sensing_range) return nlohmann::json("controller");
         if (*c.sensing_range == kInf) return nlohmann::json("inf");  // JSON has no infinity
         return nlohmann::json(*c.sensing_range);
       },
       [](SafetyConfig* c, const nlohmann::json& v) {
         if (v == "controller") {
           c->sensing_range.reset();
         } else if (v == "inf") {
           c->sensing_range = kInf;
         } else {
           c->sensing_range = v.get<double>();
         }
       }},
      Number<double>("braking_decel", K::kReal, "m/s^2", 0.0, false, kInf, true,
                     [](SafetyConfig* c) { return &c->problem.braking_decel; },
                     "b of the braking term (room to stop at b before contact); 0: the paper's "
                     "next-position constraint"),
      Number<double>("gamma", K::kReal, "1", 0.0, true, 1.0, false,
                     [](SafetyConfig* c) { return &c->problem.cbf_gamma; },
                     "cbf: h(x_{t+1}) >= (1 - gamma) h(x_t); ipopt: fixed at 1"),
      Number<double>("margin", K::kReal, "m", 0.0, false, kInf, true,
                     [](SafetyConfig* c) { return &c->problem.margin; },
                     "added to every collision threshold"),
      Number<double>("nearby_slack", K::kReal, "m", 0.0, false, kInf, true,
                     [](SafetyConfig* c) { return &c->problem.nearby_slack; },
                     "constrain an entity if some command could bring its slack below this"),
      Number<int>("max_constraints", K::kInt, "", 1, false, 64, false,
                  [](SafetyConfig* c) { return &c->problem.max_constraints; },
                  "most collision constraints per step, smallest slack first"),
      Number<double>("limit_shrink", K::kReal, "1", 0.0, false, 0.01, true,
                     [](SafetyConfig* c) { return &c->problem.limit_shrink; },
                     "relative shrink of a_max and v_max inside the solver"),
      {"fallback", K::kChoice, "", 0, 0, false, false, {"nominal", "brake"},
       "when no safe command is found: the wrapped controller's command (paper) or brake",
       [](const SafetyConfig& c) { return nlohmann::json(ToString(c.fallback)); },
       [](SafetyConfig* c, const nlohmann::json& v) {
         c->fallback = v.get<std::string>() == "brake" ? FallbackMode::kBrake
                                                       : FallbackMode::kNominal;
       }},
      Number<bool>("analytic_projection", K::kBool, "", 0, false, 0, false,
                   [](SafetyConfig* c) { return &c->analytic_projection; },
                   "certified active-set solve before Ipopt"),
      Number<int>("analytic_collision_rows", K::kInt, "", 1, false, 3, false,
                  [](SafetyConfig* c) { return &c->analytic_collision_rows; },
                  "most collision constraints an analytic active set holds"),
      Number<double>("time_budget_ms", K::kReal, "ms", 0.0, true, kInf, true,
                     [](SafetyConfig* c) { return &c->ipopt.time_budget_ms; },
                     "wall-clock budget of one Ipopt solve (paper: 20 ms)"),
      Number<int>("max_iterations", K::kInt, "", 1, false, 100000, false,
                  [](SafetyConfig* c) { return &c->ipopt.max_iterations; },
                  "Ipopt max_iter (the deterministic budget)"),
      Number<double>("tolerance", K::kReal, "m/s^2", 0.0, true, kInf, true,
                     [](SafetyConfig* c) { return &c->ipopt.tolerance; }, "Ipopt tol"),
      Number<double>("constraint_tolerance", K::kReal, "m/s^2", 0.0, true, kInf, true,
                     [](SafetyConfig* c) { return &c->ipopt.constraint_tolerance; },
                     "Ipopt constr_viol_tol"),
      {"mu_strategy", K::kChoice, "", 0, 0, false, false, {"monotone", "adaptive"},
       "Ipopt mu_strategy",
       [](const SafetyConfig& c) { return nlohmann::json(c.ipopt.mu_strategy); },
       [](SafetyConfig* c, const nlohmann::json& v) { c->ipopt.mu_strategy = v.get<std::string>(); }},
      Number<double>("mu_init", K::kReal, "", 0.0, true, kInf, true,
                     [](SafetyConfig* c) { return &c->ipopt.mu_init; }, "Ipopt mu_init"),
      Number<double>("bound_push", K::kReal, "", 0.0, true, kInf, true,
                     [](SafetyConfig* c) { return &c->ipopt.bound_push; },
                     "Ipopt bound_push and bound_frac"),
  };
  return params;
}

const Param* Find(const std::string& key) {
  for (const Param& p : Params()) {
    if (key == p.name) return &p;
  }
  return nullptr;
}

std::string KnownKeys() {
  std::string s;
  for (const Param& p : Params()) s += (s.empty() ? "" : ", ") + std::string(p.name);
  return s;
}

std::string Bounds(const Param& p) {
  switch (p.kind) {
    case Param::kReal:
    case Param::kInt:
      return std::string(p.lo_open ? "(" : "[") + Text(p.lo) + ", " + Text(p.hi) +
             (p.hi_open ? ")" : "]");
    case Param::kBool: return "true | false";
    case Param::kChoice: {
      std::string s;
      for (const std::string& c : p.choices) s += (s.empty() ? "" : " | ") + c;
      return s;
    }
    case Param::kRange: return "(0, inf) | inf | controller";
  }
  return "";
}

// Checks a value of `p` (as JSON) against its declaration; `where` prefixes the message.
void Check(const Param& p, const nlohmann::json& v, const std::string& where) {
  auto fail = [&](const std::string& what) {
    throw ConfigError(where + p.name + ": value " + v.dump() + " " + what);
  };
  if (p.kind == Param::kChoice) {
    for (const std::string& c : p.choices) {
      if (v == c) return;
    }
    fail("is not one of " + Bounds(p));
  }
  if (p.kind == Param::kBool) return;
  if (p.kind == Param::kRange && (v == "controller" || v == "inf")) return;
  if (!v.is_number()) fail("is not a number");
  const double x = v.get<double>();
  const bool ok = !std::isnan(x) && (p.lo_open ? x > p.lo : x >= p.lo) &&
                  (p.hi_open ? x < p.hi : x <= p.hi) &&
                  std::isfinite(x);
  if (!ok) fail("must be in " + Bounds(p));
}

[[noreturn]] void FailText(const std::string& where, const Param& p, const std::string& text,
                          const std::string& what) {
  throw ConfigError(where + p.name + ": value '" + text + "' " + what);
}

// Text from the command line or a YAML scalar to the JSON value of `p`.
nlohmann::json FromText(const Param& p, const std::string& text, const std::string& where) {
  auto fail = [&](const std::string& what) { FailText(where, p, text, what); };
  switch (p.kind) {
    case Param::kChoice: return text;
    case Param::kBool:
      if (text == "true" || text == "1") return true;
      if (text == "false" || text == "0") return false;
      FailText(where, p, text, "is not a boolean (true/false)");
    case Param::kRange:
      if (text == "controller" || text == "inf") return text;
      [[fallthrough]];
    case Param::kReal: {
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno != 0) fail("is not a number");
      return v;
    }
    case Param::kInt: {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno != 0 || v < p.lo || v > p.hi) {
        fail("is not an integer in " + Bounds(p));
      }
      return static_cast<int>(v);
    }
  }
  FailText(where, p, text, "cannot be read");
}

// Applies key = text to `config`; a key may appear once per spec.
void Apply(const std::string& key, const std::string& text, const std::string& where,
           std::set<std::string>* seen, SafetyConfig* config) {
  const Param* p = Find(key);
  if (p == nullptr) {
    throw ConfigError(where + key + ": unknown safety parameter (known: " + KnownKeys() + ")");
  }
  if (!seen->insert(key).second) throw ConfigError(where + key + ": given more than once");
  if (key == "gamma" && config->mode != SafetyMode::kCbf) {
    throw ConfigError(where + "gamma: only the cbf mode has a gamma (value '" + text + "')");
  }
  const nlohmann::json v = FromText(*p, text, where);
  Check(*p, v, where);
  p->set(config, v);
}

bool IsYamlPath(const std::string& spec) {
  auto ends = [&](const std::string& suffix) {
    return spec.size() > suffix.size() &&
           spec.compare(spec.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  return ends(".yaml") || ends(".yml");
}

}  // namespace

SafetyConfig DefaultSafetyConfig(const std::string& mode) {
  SafetyConfig c;
  if (mode == "ipopt") {
    c.mode = SafetyMode::kProjection;
    c.problem.braking_decel = 0.0;  // the paper's constraint
    c.problem.cbf_gamma = 1.0;
  } else if (mode == "cbf") {
    c.mode = SafetyMode::kCbf;
    // The braking-aware barrier; b, gamma and the fallback as chosen on validation episodes
    // (scripts/select-safety-mode.sh, seed 2) for DREAM.
    c.problem.braking_decel = 0.5;
    c.problem.cbf_gamma = 0.3;
    c.fallback = FallbackMode::kBrake;
  } else {
    throw ConfigError("--safety: mode '" + mode + "' is not one of none, ipopt, cbf (or a .yaml file)");
  }
  return c;
}

std::optional<SafetyConfig> ParseSafetySpec(const std::string& spec) {
  if (spec == "none") return std::nullopt;
  std::set<std::string> seen;
  if (IsYamlPath(spec)) {
    const YAML::Node root = io::LoadYamlFile(spec);
    io::MapReader r(root, spec);
    std::string mode;
    r.Require("mode", &mode);
    if (mode == "none") r.Fail("mode", "value 'none' makes no layer: use --safety none");
    if (mode != "ipopt" && mode != "cbf") r.Fail("mode", "value '" + mode + "' is not one of ipopt, cbf");
    SafetyConfig config = DefaultSafetyConfig(mode);
    for (const Param& p : Params()) {
      if (!r.Has(p.name)) continue;
      const YAML::Node node = r.Node(p.name);
      if (!node.IsScalar()) r.Fail(p.name, "must be a scalar");
      Apply(p.name, node.Scalar(), spec + ": ", &seen, &config);
    }
    r.Finish();
    ValidateSafetyConfig(config);
    return config;
  }
  std::stringstream parts(spec);
  std::string part;
  std::getline(parts, part, ',');
  SafetyConfig config = DefaultSafetyConfig(part);
  while (std::getline(parts, part, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) {
      throw ConfigError("--safety: option '" + part + "' in '" + spec + "' is not key=value");
    }
    Apply(part.substr(0, eq), part.substr(eq + 1), "--safety: ", &seen, &config);
  }
  ValidateSafetyConfig(config);
  return config;
}

void ValidateSafetyConfig(const SafetyConfig& config) {
  for (const Param& p : Params()) Check(p, p.get(config), "safety: ");
  if (config.mode == SafetyMode::kProjection && config.problem.cbf_gamma != 1.0) {
    throw ConfigError("safety: gamma: value " + Text(config.problem.cbf_gamma) +
                      " needs mode cbf (mode ipopt is gamma = 1)");
  }
}

nlohmann::json SafetyParamsJson(const SafetyConfig& config) {
  nlohmann::json j;
  j["mode"] = ToString(config.mode);
  for (const Param& p : Params()) j[p.name] = p.get(config);
  return j;
}

std::string SafetyParamsHelp() {
  const SafetyConfig ipopt = DefaultSafetyConfig("ipopt");
  const SafetyConfig cbf = DefaultSafetyConfig("cbf");
  std::ostringstream s;
  s << "--safety none | ipopt[,key=value...] | cbf[,key=value...] | FILE.yaml (mode: ipopt|cbf "
       "plus the same keys)\n";
  for (const Param& p : Params()) {
    s << "  " << p.name << (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) << " in "
      << Bounds(p) << ", default ipopt " << p.get(ipopt).dump() << ", cbf " << p.get(cbf).dump()
      << ": " << p.doc << "\n";
  }
  return s.str();
}

}  // namespace vp::safety
