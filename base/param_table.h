#pragma once
/// Settable fields of a plain config struct, each declared once in a table (OMPL's
/// `declareParam`, Drake's `DRAKE_NVP`): name, kind, bounds, unit, meaning and how to read and
/// write the member. One table then drives every consumer: a YAML reader, `key=value` option
/// strings, validation of a struct built in code, the help text and the summary.json echo.
/// Used by the scenario reader (core/scenario.cc), the OMPL options (planners/ompl_config.cc) and
/// the safety layer's settings (safety/safety_spec.cc).
///
/// Messages: validation and option strings throw ConfigError "<field>: value <v> <rule>"; the
/// YAML reader goes through MapReader, "<file>: <field>: value '<yaml text>' <rule>".

#include "base/config_reader.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace vp::io {

/// How a field's value is read from text, YAML and JSON.
enum class ParamKind {
  kReal,    ///< double, finite; or one of `choices`, words get/set translate ("inf", "controller")
  kInt,     ///< int (32-bit)
  kInt64,   ///< std::int64_t
  kSeed32,  ///< std::uint32_t, read as an integer in [0, 2^32)
  kUint64,  ///< std::uint64_t, any value
  kBool,
  kChoice,  ///< one of `choices` (the member may be an enum: get/set translate)
  kText,    ///< any string
  kVec3,    ///< Eigen::Vector3d of finite numbers, JSON [x, y, z]
};

constexpr double kNoBound = std::numeric_limits<double>::infinity();

/// One settable field of `Config`. Numbers lie in [lo, hi], open at an end where `*_open`
/// (hi = inf: no upper bound, lo = -inf: none); `rule` replaces the derived phrase of a
/// violation ("must be > 0") where the bounds alone do not say it, `bounds` the derived bounds
/// of the help ("(0, inf)"); `also` is a cross-field check returning an error phrase or "".
template <typename Config>
struct Param {
  const char* name = "";  ///< "key", or "section.key" for a field of a nested YAML mapping
  ParamKind kind = ParamKind::kReal;
  const char* unit = "";
  double lo = -kNoBound, hi = kNoBound;
  bool lo_open = false, hi_open = false;
  std::vector<std::string> choices;  ///< kChoice; kReal: words admitted beside the numbers
  std::string rule;
  const char* doc = "";
  std::function<nlohmann::json(const Config&)> get;
  std::function<void(Config*, const nlohmann::json&)> set;
  std::function<std::string(const Config&)> also;
  std::string bounds;
  bool required = false;     ///< the YAML reader rejects a file without it
  const char* alias = nullptr;  ///< a second, flat name (e.g. Python keyword arguments)
};

// --- Pieces that do not depend on the config type (param_table.cc) ---------------------------

/// `v` as messages and help print it (ostream default precision: 0.1, 1e+06).
std::string NumberText(double v);
std::string JoinText(const std::vector<std::string>& items, const char* separator);
/// Throws ConfigError("<field>: value <value> <what>").
[[noreturn]] void FailValue(const std::string& field, const std::string& value, const std::string& what);
/// Text to numbers; throw FailValue(key, "'<text>'", "is not a number" / ...).
double ParseReal(const std::string& key, const std::string& text);
std::int64_t ParseInteger(const std::string& key, const std::string& text);
bool ParseBoolean(const std::string& key, const std::string& text);
/// A JSON value as messages print it: numbers plain, strings quoted.
std::string JsonValueText(const nlohmann::json& v);
/// "(0, inf)", "[0, 1]".
std::string IntervalText(double lo, bool lo_open, double hi, bool hi_open);
/// Finite and inside the interval.
bool InInterval(double x, double lo, bool lo_open, double hi, bool hi_open);

// --- Builders ---------------------------------------------------------------------------------

/// A field read and written through a member pointer (`&Config::dt`).
template <typename Config, typename T>
Param<Config> Field(const char* name, ParamKind kind, const char* unit, double lo, bool lo_open,
                    double hi, bool hi_open, T Config::*member, const char* doc,
                    std::string rule = "") {
  Param<Config> p;
  p.name = name;
  p.kind = kind;
  p.unit = unit;
  p.lo = lo;
  p.hi = hi;
  p.lo_open = lo_open;
  p.hi_open = hi_open;
  p.rule = std::move(rule);
  p.doc = doc;
  p.get = [member](const Config& c) { return nlohmann::json(c.*member); };
  p.set = [member](Config* c, const nlohmann::json& v) { c->*member = v.template get<T>(); };
  return p;
}

/// A field of a nested struct, reached through an accessor (`[](Config* c) { return &c->a.b; }`).
template <typename Config, typename T>
Param<Config> Field(const char* name, ParamKind kind, const char* unit, double lo, bool lo_open,
                    double hi, bool hi_open, T* (*access)(Config*), const char* doc,
                    std::string rule = "") {
  Param<Config> p;
  p.name = name;
  p.kind = kind;
  p.unit = unit;
  p.lo = lo;
  p.hi = hi;
  p.lo_open = lo_open;
  p.hi_open = hi_open;
  p.rule = std::move(rule);
  p.doc = doc;
  p.get = [access](const Config& c) { return nlohmann::json(*access(const_cast<Config*>(&c))); };
  p.set = [access](Config* c, const nlohmann::json& v) { *access(c) = v.template get<T>(); };
  return p;
}

/// A 3-vector field (JSON [x, y, z]); each component must lie in [lo, hi].
template <typename Config>
Param<Config> Vec3Field(const char* name, const char* unit, double lo, double hi,
                        Eigen::Vector3d Config::*member, const char* doc) {
  Param<Config> p;
  p.name = name;
  p.kind = ParamKind::kVec3;
  p.unit = unit;
  p.lo = lo;
  p.hi = hi;
  p.doc = doc;
  p.get = [member](const Config& c) {
    const Eigen::Vector3d& v = c.*member;
    return nlohmann::json{v[0], v[1], v[2]};
  };
  p.set = [member](Config* c, const nlohmann::json& v) {
    c->*member = Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  };
  return p;
}

/// A string field with a closed list of values (get/set translate an enum member).
template <typename Config>
Param<Config> Choice(const char* name, std::vector<std::string> choices, const char* doc,
                     std::function<nlohmann::json(const Config&)> get,
                     std::function<void(Config*, const nlohmann::json&)> set, std::string rule = "") {
  Param<Config> p;
  p.name = name;
  p.kind = ParamKind::kChoice;
  p.choices = std::move(choices);
  p.rule = std::move(rule);
  p.doc = doc;
  p.get = std::move(get);
  p.set = std::move(set);
  return p;
}

/// An enum member with a closed list of names, e.g. {{"nominal", Fallback::kNominal}, ...}:
/// text, YAML and JSON carry the name, the member the enum value.
template <typename Config, typename E>
Param<Config> EnumChoice(const char* name, std::vector<std::pair<std::string, E>> values,
                         E Config::*member, const char* doc, std::string rule = "") {
  std::vector<std::string> names;
  for (const auto& v : values) names.push_back(v.first);
  auto get = [member, values](const Config& c) {
    for (const auto& v : values) {
      if (v.second == c.*member) return nlohmann::json(v.first);
    }
    return nlohmann::json(static_cast<int>(c.*member));  // not a declared value: fails Admissible
  };
  // An enum cannot hold an unknown name: it fails when set, with the phrase RuleText gives.
  const std::string what = rule.empty() ? "must be one of " + JoinText(names, ", ") : rule;
  auto set = [name, member, values, what](Config* c, const nlohmann::json& j) {
    for (const auto& v : values) {
      if (j == v.first) {
        c->*member = v.second;
        return;
      }
    }
    FailValue(name, JsonValueText(j), what);
  };
  return Choice<Config>(name, std::move(names), doc, get, set, std::move(rule));
}

// --- Table functions ----------------------------------------------------------------------------

template <typename Config>
const Param<Config>* FindParam(const std::vector<Param<Config>>& params, const std::string& key) {
  for (const Param<Config>& p : params) {
    if (key == p.name || (p.alias != nullptr && key == p.alias)) return &p;
  }
  return nullptr;
}

template <typename Config>
std::vector<std::string> ParamNames(const std::vector<Param<Config>>& params) {
  std::vector<std::string> names;
  for (const Param<Config>& p : params) names.push_back(p.name);
  return names;
}

/// The bounds of `p` for help, e.g. "(0, inf)", "[1, 1000]", "RRT | SST".
template <typename Config>
std::string BoundsText(const Param<Config>& p) {
  if (!p.bounds.empty()) return p.bounds;
  switch (p.kind) {
    case ParamKind::kBool: return "true | false";
    case ParamKind::kChoice: return JoinText(p.choices, " | ");
    case ParamKind::kSeed32: return "[0, 2^32)";
    case ParamKind::kUint64: return "[0, 2^64)";
    case ParamKind::kText: return "text";
    default: {
      std::string s = IntervalText(p.lo, p.lo_open, p.hi, p.hi_open);
      for (const std::string& word : p.choices) s += " | " + word;  // kReal's words
      return s;
    }
  }
}

/// The phrase of a bound violation: `rule` if given, else "must be > 0", "must be >= 1",
/// "must be finite", "must be in [0, 1]" or "must be one of a, b".
template <typename Config>
std::string RuleText(const Param<Config>& p) {
  if (!p.rule.empty()) return p.rule;
  if (p.kind == ParamKind::kChoice) return "must be one of " + JoinText(p.choices, ", ");
  if (p.hi == kNoBound) {
    if (p.lo == -kNoBound) return "must be finite";
    return (p.lo_open ? "must be > " : "must be >= ") + NumberText(p.lo);
  }
  return "must be in " + IntervalText(p.lo, p.lo_open, p.hi, p.hi_open);
}

/// Whether the JSON value `v` satisfies the bounds or choices of `p`.
template <typename Config>
bool Admissible(const Param<Config>& p, const nlohmann::json& v) {
  switch (p.kind) {
    case ParamKind::kBool:
    case ParamKind::kSeed32:
    case ParamKind::kUint64:
    case ParamKind::kText: return true;  // every value of the type is valid
    case ParamKind::kChoice:
      for (const std::string& c : p.choices) {
        if (v == c) return true;
      }
      return false;
    case ParamKind::kVec3:
      for (const nlohmann::json& x : v) {
        if (!InInterval(x.get<double>(), p.lo, p.lo_open, p.hi, p.hi_open)) return false;
      }
      return true;
    case ParamKind::kReal:
      if (v.is_string()) {
        for (const std::string& word : p.choices) {
          if (v == word) return true;
        }
        return false;
      }
      break;
    case ParamKind::kInt:
    case ParamKind::kInt64: break;
  }
  return InInterval(v.get<double>(), p.lo, p.lo_open, p.hi, p.hi_open);
}

/// Checks the value of `p` in `config`; throws ConfigError "<field>: value <v> <rule>".
template <typename Config>
void CheckParam(const Param<Config>& p, const Config& config) {
  const nlohmann::json v = p.get(config);
  if (!Admissible(p, v)) FailValue(p.name, JsonValueText(v), RuleText(p));
  if (p.also) {
    const std::string what = p.also(config);
    if (!what.empty()) FailValue(p.name, JsonValueText(v), what);
  }
}

/// Every field of the table, in order.
template <typename Config>
void CheckParams(const std::vector<Param<Config>>& params, const Config& config) {
  for (const Param<Config>& p : params) CheckParam(p, config);
}

/// Text of a `key=value` option to the JSON value of `p` (not yet checked against its bounds).
template <typename Config>
nlohmann::json ParamFromText(const Param<Config>& p, const std::string& key, const std::string& text) {
  switch (p.kind) {
    case ParamKind::kReal:
      for (const std::string& word : p.choices) {
        if (text == word) return text;
      }
      return ParseReal(key, text);
    case ParamKind::kInt: {
      const std::int64_t v = ParseInteger(key, text);
      if (v < -(1LL << 31) || v >= (1LL << 31)) FailValue(key, text, "is out of range");
      return static_cast<int>(v);
    }
    case ParamKind::kInt64: return ParseInteger(key, text);
    case ParamKind::kSeed32: {
      const std::int64_t v = ParseInteger(key, text);
      if (v < 0 || v > 0xFFFFFFFFLL) FailValue(key, text, RuleText(p));
      return static_cast<std::uint32_t>(v);
    }
    case ParamKind::kBool: return ParseBoolean(key, text);
    case ParamKind::kChoice:
    case ParamKind::kText: return text;
    case ParamKind::kUint64:
    case ParamKind::kVec3: break;
  }
  FailValue(key, "'" + text + "'", "cannot be set from text");
}

/// {name: value} for every field; a dotted name nests ("uav.count" -> {"uav": {"count": 6}}).
template <typename Config>
nlohmann::json ParamsJson(const std::vector<Param<Config>>& params, const Config& config) {
  nlohmann::json j = nlohmann::json::object();
  for (const Param<Config>& p : params) {
    std::string pointer = "/" + std::string(p.name);
    for (char& c : pointer) c = c == '.' ? '/' : c;
    j[nlohmann::json::json_pointer(pointer)] = p.get(config);
  }
  return j;
}

/// One line per field: "  name [unit] in bounds, default <v>: doc".
template <typename Config>
std::string ParamsHelp(const std::vector<Param<Config>>& params, const Config& defaults) {
  std::string s;
  for (const Param<Config>& p : params) {
    s += "  " + std::string(p.name) + (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) +
         " in " + BoundsText(p) + ", default " + p.get(defaults).dump() + ": " + p.doc + "\n";
  }
  return s;
}

/// The table as Markdown, one row per field: key, unit, range, one column per entry of
/// `defaults` (its label, the value in that config), meaning. What the docs' parameter tables
/// are generated from (`vertiport params --markdown`).
template <typename Config>
std::string ParamsMarkdown(const std::vector<Param<Config>>& params,
                           const std::vector<std::pair<std::string, Config>>& defaults) {
  auto cell = [](std::string text) {
    std::string out;
    for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  std::string s = "| key | unit | range |";
  std::string rule = "|---|---|---|";
  for (const auto& d : defaults) {
    s += " " + d.first + " |";
    rule += "---|";
  }
  s += " meaning |\n" + rule + "---|\n";
  for (const Param<Config>& p : params) {
    s += "| `" + std::string(p.name) + "` | " + cell(p.unit) + " | " + cell(BoundsText(p)) + " |";
    for (const auto& d : defaults) s += " " + cell(p.get(d.second).dump()) + " |";
    s += " " + cell(p.doc) + (p.required ? " (required)" : "") + " |\n";
  }
  return s;
}

// The YAML reading of one field (param_table.cc): `get` gives the current value, `set` stores.
void ReadYamlField(MapReader* reader, const std::string& key, ParamKind kind, double lo,
                   bool lo_open, double hi, bool hi_open, const std::vector<std::string>& choices,
                   const std::string& rule, bool required, const nlohmann::json& current,
                   const std::function<void(const nlohmann::json&)>& set);

/// Reads every field of the table from the YAML mapping of `top`: "section.key" from the nested
/// mapping `section` (absent: the section's fields keep their values). Consecutive fields of one
/// section are read from one nested reader, which then rejects unknown keys (Finish); `top`'s
/// own Finish is the caller's, after any fields it reads by hand. Values outside the bounds fail
/// with MapReader's message, "value '<yaml text>' <rule>"; cross-field checks (`also`) are
/// left to CheckParams.
template <typename Config>
void ReadParams(const std::vector<Param<Config>>& params, MapReader* top, Config* config) {
  std::size_t i = 0;
  while (i < params.size()) {
    const std::string name = params[i].name;
    const auto dot = name.find('.');
    const std::string section = dot == std::string::npos ? "" : name.substr(0, dot);
    std::size_t end = i;
    while (end < params.size()) {
      const std::string n = params[end].name;
      const auto d = n.find('.');
      if ((d == std::string::npos ? "" : n.substr(0, d)) != section) break;
      ++end;
    }
    auto read_run = [&](MapReader* reader) {
      for (std::size_t k = i; k < end; ++k) {
        const Param<Config>& p = params[k];
        const std::string key = section.empty() ? std::string(p.name) : std::string(p.name).substr(dot + 1);
        ReadYamlField(reader, key, p.kind, p.lo, p.lo_open, p.hi, p.hi_open, p.choices, RuleText(p),
                      p.required, p.get(*config),
                      [&p, config](const nlohmann::json& v) { p.set(config, v); });
      }
    };
    if (section.empty()) {
      read_run(top);
    } else if (top->Has(section)) {
      MapReader child = top->Child(section);
      read_run(&child);
      child.Finish();
    }
    i = end;
  }
}

}  // namespace vp::io
