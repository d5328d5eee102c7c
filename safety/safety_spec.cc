#include "safety/safety_spec.h"

#include "base/config_reader.h"
#include "base/param_table.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <set>
#include <sstream>
#include <vector>

namespace vp::safety {
namespace {

using io::ConfigError;
using io::kNoBound;
using K = io::ParamKind;
using Param = io::Param<SafetyConfig>;

Param Real(const char* name, const char* unit, double lo, bool lo_open, double hi, bool hi_open,
           double* (*access)(SafetyConfig*), const char* doc) {
  return io::Field(name, K::kReal, unit, lo, lo_open, hi, hi_open, access, doc);
}
Param Int(const char* name, int lo, int hi, int* (*access)(SafetyConfig*), const char* doc) {
  return io::Field(name, K::kInt, "", lo, false, hi, false, access, doc);
}

// The one list of the layer's parameters: the `--safety` keys and YAML files, validation, the
// help text and summary.json's `safety_params`. `mode` is not in it: it picks the defaults.
const std::vector<Param>& Params() {
  static const std::vector<Param> params = [] {
    Param range = Real("sensing_range", "m", 0.0, true, kNoBound, true, nullptr,
                       "entities within this surface distance are known to the layer; "
                       "'controller': the wrapped controller's range, 'inf': the whole airspace");
    range.choices = {"inf", "controller"};  // JSON has no infinity: the echo says "inf"
    range.get = [](const SafetyConfig& c) {
      if (!c.sensing_range) return nlohmann::json("controller");
      if (*c.sensing_range == kNoBound) return nlohmann::json("inf");
      return nlohmann::json(*c.sensing_range);
    };
    range.set = [](SafetyConfig* c, const nlohmann::json& v) {
      if (v == "controller") {
        c->sensing_range.reset();
      } else if (v == "inf") {
        c->sensing_range = kNoBound;
      } else {
        c->sensing_range = v.get<double>();
      }
    };
    Param gamma = Real("gamma", "1", 0.0, true, 1.0, false,
                       [](SafetyConfig* c) { return &c->problem.cbf_gamma; },
                       "cbf: h(x_{t+1}) >= (1 - gamma) h(x_t); ipopt: fixed at 1");
    gamma.also = [](const SafetyConfig& c) {
      return c.mode == SafetyMode::kProjection && c.problem.cbf_gamma != 1.0
                 ? std::string("needs mode cbf (mode ipopt is gamma = 1)")
                 : std::string();
    };
    std::vector<Param> p = {
        range,
        Real("braking_decel", "m/s^2", 0.0, false, kNoBound, true,
             [](SafetyConfig* c) { return &c->problem.braking_decel; },
             "b of the braking term (room to stop at b before contact); 0: the paper's "
             "next-position constraint"),
        gamma,
        Real("margin", "m", 0.0, false, kNoBound, true,
             [](SafetyConfig* c) { return &c->problem.margin; }, "added to every collision threshold"),
        Real("nearby_slack", "m", 0.0, false, kNoBound, true,
             [](SafetyConfig* c) { return &c->problem.nearby_slack; },
             "constrain an entity if some command could bring its slack below this"),
        Int("max_constraints", 1, 64, [](SafetyConfig* c) { return &c->problem.max_constraints; },
            "most collision constraints per step, smallest slack first"),
        Real("limit_shrink", "1", 0.0, false, 0.01, true,
             [](SafetyConfig* c) { return &c->problem.limit_shrink; },
             "relative shrink of a_max and v_max inside the solver"),
        io::EnumChoice<SafetyConfig, FallbackMode>(
            "fallback", {{"nominal", FallbackMode::kNominal}, {"brake", FallbackMode::kBrake}},
            &SafetyConfig::fallback,
            "when no safe command is found: the wrapped controller's command (paper) or brake"),
        io::Field("analytic_projection", K::kBool, "", 0, false, 0, false,
                  &SafetyConfig::analytic_projection, "certified active-set solve before Ipopt"),
        io::Field("analytic_collision_rows", K::kInt, "", 1, false, 3, false,
                  &SafetyConfig::analytic_collision_rows,
                  "most collision constraints an analytic active set holds"),
        Real("time_budget_ms", "ms", 0.0, true, kNoBound, true,
             [](SafetyConfig* c) { return &c->ipopt.time_budget_ms; },
             "wall-clock budget of one Ipopt solve (paper: 20 ms)"),
        Int("max_iterations", 1, 100000, [](SafetyConfig* c) { return &c->ipopt.max_iterations; },
            "Ipopt max_iter (the deterministic budget)"),
        Real("tolerance", "m/s^2", 0.0, true, kNoBound, true,
             [](SafetyConfig* c) { return &c->ipopt.tolerance; }, "Ipopt tol"),
        Real("constraint_tolerance", "m/s^2", 0.0, true, kNoBound, true,
             [](SafetyConfig* c) { return &c->ipopt.constraint_tolerance; }, "Ipopt constr_viol_tol"),
        io::Choice<SafetyConfig>(
            "mu_strategy", {"monotone", "adaptive"}, "Ipopt mu_strategy",
            [](const SafetyConfig& c) { return nlohmann::json(c.ipopt.mu_strategy); },
            [](SafetyConfig* c, const nlohmann::json& v) { c->ipopt.mu_strategy = v.get<std::string>(); }),
        Real("mu_init", "", 0.0, true, kNoBound, true,
             [](SafetyConfig* c) { return &c->ipopt.mu_init; }, "Ipopt mu_init"),
        Real("bound_push", "", 0.0, true, kNoBound, true,
             [](SafetyConfig* c) { return &c->ipopt.bound_push; }, "Ipopt bound_push and bound_frac"),
    };
    // The layer's messages: "must be in (0, inf)", "is not one of nominal | brake".
    for (Param& q : p) {
      q.rule = (q.kind == K::kChoice ? "is not one of " : "must be in ") + io::BoundsText(q);
    }
    return p;
  }();
  return params;
}

// Checks a value of `p` (as JSON) against its declaration; `where` prefixes the message, which
// prints the value as JSON ("-1.0", "\"stop\"").
void Check(const Param& p, const nlohmann::json& v, const std::string& where) {
  if (!io::Admissible(p, v)) {
    throw ConfigError(where + p.name + ": value " + v.dump() + " " + io::RuleText(p));
  }
}

// Text from the command line or a YAML scalar to the JSON value of `p` (not yet checked).
nlohmann::json FromText(const Param& p, const std::string& text, const std::string& where) {
  if (p.kind == K::kInt) {  // the layer names the bounds as soon as it reads an integer
    bool integer = true;
    std::int64_t v = 0;
    try {
      v = io::ParseInteger(p.name, text);
    } catch (const ConfigError&) {
      integer = false;
    }
    if (!integer || v < p.lo || v > p.hi) {
      throw ConfigError(where + p.name + ": value '" + text + "' is not an integer in " +
                        io::BoundsText(p));
    }
    return static_cast<int>(v);
  }
  try {
    return io::ParamFromText(p, p.name, text);
  } catch (const ConfigError& e) {  // "<key>: value '<text>' <what>"
    throw ConfigError(where + e.what());
  }
}

// Applies key = text to `config`; a key may appear once per spec.
void Apply(const std::string& key, const std::string& text, const std::string& where,
           std::set<std::string>* seen, SafetyConfig* config) {
  const Param* p = io::FindParam(Params(), key);
  if (p == nullptr) {
    throw ConfigError(where + key + ": unknown safety parameter (known: " +
                      io::JoinText(io::ParamNames(Params()), ", ") + ")");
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
  // Every field's bounds first, then the cross-field checks.
  for (const Param& p : Params()) Check(p, p.get(config), "safety: ");
  for (const Param& p : Params()) {
    const std::string what = p.also ? p.also(config) : std::string();
    if (!what.empty()) {
      throw ConfigError("safety: " + std::string(p.name) + ": value " +
                        io::JsonValueText(p.get(config)) + " " + what);
    }
  }
}

nlohmann::json SafetyParamsJson(const SafetyConfig& config) {
  nlohmann::json j = io::ParamsJson(Params(), config);
  j["mode"] = ToString(config.mode);
  return j;
}

std::string SafetyParamsMarkdown() {
  return io::ParamsMarkdown(Params(), {{"ipopt", DefaultSafetyConfig("ipopt")}, {"cbf", DefaultSafetyConfig("cbf")}});
}

std::string SafetyParamsHelp() {
  const SafetyConfig ipopt = DefaultSafetyConfig("ipopt");
  const SafetyConfig cbf = DefaultSafetyConfig("cbf");
  std::ostringstream s;
  s << "--safety none | ipopt[,key=value...] | cbf[,key=value...] | FILE.yaml (mode: ipopt|cbf "
       "plus the same keys)\n";
  for (const Param& p : Params()) {
    s << "  " << p.name << (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) << " in "
      << io::BoundsText(p) << ", default ipopt " << p.get(ipopt).dump() << ", cbf " << p.get(cbf).dump()
      << ": " << p.doc << "\n";
  }
  return s.str();
}

std::unique_ptr<core::Controller> WithSafety(std::unique_ptr<core::Controller> controller, const std::string& spec) {
  const std::optional<SafetyConfig> config = ParseSafetySpec(spec);
  if (!config) return controller;
  return std::make_unique<SafetyLayer>(std::move(controller), *config);
}

}  // namespace vp::safety
