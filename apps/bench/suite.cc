#include "apps/bench/suite.h"

#include "apps/bench/scenario_axes.h"
#include "base/config_reader.h"
#include "geometry/vertiport_structure.h"

#include <filesystem>
#include <set>

namespace vp::bench {
namespace {

std::string Resolve(const std::string& path, const std::string& suite_file) {
  std::filesystem::path p(path);
  if (p.is_relative()) p = std::filesystem::path(suite_file).parent_path() / p;
  return p.lexically_normal().string();
}

bool IsYamlPath(const std::string& s) {
  auto ends = [&](const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
  };
  return ends(".yaml") || ends(".yml");
}

// "dream:../policies/dream.pt": families whose usage names a file argument get it resolved
// against the suite file, like every path in the project's YAML.
std::string ResolveController(const std::string& name, const core::ControllerSpec& spec,
                              const std::string& suite_file) {
  const std::string& usage = spec.usage;
  const bool file_argument = usage.size() >= 5 && usage.compare(usage.size() - 5, 5, "file>") == 0;
  if (!file_argument || spec.prefix.empty() || spec.prefix.back() != ':') return name;
  return spec.prefix + Resolve(name.substr(spec.prefix.size()), suite_file);
}

using K = io::ParamKind;
using Param = io::Param<SuiteConfig>;

constexpr std::int64_t kMaxCount = 1000000;
const char kCountRule[] = "must be in [1, 1000000]";

std::int64_t ReadCount(io::MapReader* r, const std::string& key, std::int64_t value) {
  long long v = value;
  r->Read(key, &v, [](long long x) { return x >= 1 && x <= kMaxCount; }, kCountRule);
  return v;
}

// An episode count in [1, 1000000].
Param Count(const char* name, std::int64_t SuiteConfig::*member, const char* doc) {
  Param p = io::Field(name, K::kInt64, "episodes", 1, false, double(kMaxCount), false, member, doc, kCountRule);
  p.bounds = "[1, 1000000]";
  return p;
}

// One axis value, read as a number and applied with the axis' bounds.
double ReadAxisValue(const YAML::Node& node, const std::string& where) {
  if (!node.IsScalar()) throw io::ConfigError(where + ": must be a number");
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw io::ConfigError(where + ": value '" + node.Scalar() + "' is not a number");
  }
}

// Checks a cell's scenario as loading it would: the reader's bounds (done by the axis table)
// and the model's cross-field checks against the vertiport.
void CheckCell(const ScenarioVariant& cell, const geometry::VertiportStructure& structure,
               const std::string& where) {
  try {
    core::Model model(cell.config, structure);
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(where + ": " + e.what());
  }
}

// `policies: [FILE, ...]` of entry `r` whose controller is `family` ("dream"): each file resolved
// and checked to exist; the family must take a policy file.
void ReadPolicies(io::MapReader* r, const core::ControllerRegistry& registry, const std::string& suite_file,
                  SuiteController* c) {
  const YAML::Node list = r->Node("policies");
  if (!list.IsSequence() || list.size() == 0) r->Fail("policies", "must be a non-empty list of policy files");
  const core::ControllerSpec* spec = registry.Find(c->controller + ":x.pt");
  const bool takes_policy = spec && spec->prefix == c->controller + ":" &&
                            spec->usage.find("policy file>") != std::string::npos;
  if (!takes_policy) {
    std::string known;
    for (const core::ControllerSpec& s : registry.specs()) {
      if (s.usage.find("policy file>") == std::string::npos || s.prefix.empty()) continue;
      known += (known.empty() ? "" : ", ") + s.prefix.substr(0, s.prefix.size() - 1);
    }
    r->Fail("policies", "controller '" + c->controller + "' takes no policy file (policies need one of: " +
                            (known.empty() ? std::string("none in this build") : known) + ")");
  }
  std::set<std::string> seen;
  for (std::size_t j = 0; j < list.size(); ++j) {
    const std::string field = "policies[" + std::to_string(j) + "]";
    if (!list[j].IsScalar() || list[j].Scalar().empty()) r->Fail(field, "must be a policy file");
    const std::string file = list[j].Scalar();
    const std::string resolved = Resolve(file, suite_file);
    if (!std::filesystem::is_regular_file(resolved)) {
      r->Fail(field, "file '" + file + "' does not exist (" + resolved + ")");
    }
    if (!seen.insert(resolved).second) r->Fail(field, "file '" + file + "' is listed twice");
    c->policies.push_back(file);
    c->runs_resolved.push_back(spec->prefix + resolved);
  }
}

}  // namespace

SuiteController SuiteController::Run(int r) const {
  SuiteController c = *this;
  if (multi_seed()) c.controller_resolved = runs_resolved.at(static_cast<std::size_t>(r));
  return c;
}

void CheckRunNetworks(const SuiteController& c,
                      const std::function<nlohmann::json(const std::string& file)>& describe) {
  if (!c.multi_seed()) return;
  auto file_of = [&](std::size_t r) { return c.runs_resolved[r].substr(c.runs_resolved[r].find(':') + 1); };
  const nlohmann::json first = describe(file_of(0));
  for (std::size_t r = 1; r < c.runs_resolved.size(); ++r) {
    const nlohmann::json network = describe(file_of(r));
    for (const char* key : {"encoder", "sensing_range_m"}) {
      const nlohmann::json v = network.value(key, nlohmann::json()), v0 = first.value(key, nlohmann::json());
      if (v != v0) {
        throw io::ConfigError("policies[" + std::to_string(r) + "]: " + key + ": value " + v.dump() + " of '" +
                              c.policies[r] + "' differs from " + v0.dump() + " of policies[0] '" + c.policies[0] + "'");
      }
    }
  }
}

const std::vector<Param>& SuiteParams() {
  static const std::vector<Param> params = [] {
    Param scenario = io::Field("scenario", K::kText, "", 0, false, 0, false, &SuiteConfig::scenario,
                               "base scenario file (relative to the suite file)");
    scenario.required = true;
    Param sweep = Count("sweep_episodes", &SuiteConfig::sweep_episodes,
                        "episodes of each sweep cell and point (default: episodes)");
    sweep.get = [](const SuiteConfig& c) {
      return nlohmann::json(c.sweep_episodes > 0 ? c.sweep_episodes : c.episodes);
    };
    return std::vector<Param>{
        scenario,
        Count("episodes", &SuiteConfig::episodes, "episodes of each base cell (paper Table II)"),
        sweep,
        Count("block_episodes", &SuiteConfig::block_episodes,
              "episodes per work unit: what MPI ranks share; the numbers do not depend on it"),
        io::Field("seed", K::kUint64, "", 0, false, 0, false, &SuiteConfig::seed,
                  "seed of every cell's episodes (cell k flies episodes 0, 1, ... of it)"),
    };
  }();
  return params;
}

Suite LoadSuite(const std::string& path, const core::ControllerRegistry& registry,
                std::int64_t episodes_override) {
  io::MapReader top(io::LoadYamlFile(path), path);
  Suite s;
  s.file = path;
  io::ReadParams(SuiteParams(), &top, static_cast<SuiteConfig*>(&s));
  s.scenario = Resolve(s.scenario, path);
  if (s.sweep_episodes == 0) s.sweep_episodes = s.episodes;

  if (!top.Has("controllers")) top.Fail("controllers", "is required but missing");
  const YAML::Node list = top.Node("controllers");
  if (!list.IsSequence() || list.size() == 0) top.Fail("controllers", "must be a non-empty list");
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string field = "controllers[" + std::to_string(i) + "]";
    if (!list[i].IsMap()) top.Fail(field, "must be a mapping {controller: ..., safety: ...}");
    io::MapReader r(list[i], path, field);
    SuiteController c;
    r.Require("controller", &c.controller);
    r.Read("safety", &c.safety);
    r.Read("sweeps", &c.sweeps);
    if (r.Has("sweep_episodes")) c.sweep_episodes = ReadCount(&r, "sweep_episodes", 1);
    std::string label;
    r.Read("label", &label);
    if (r.Has("policies")) {
      ReadPolicies(&r, registry, path, &c);
      c.controller_resolved = c.runs_resolved.front();
    }
    r.Finish();
    if (!c.multi_seed()) {
      const core::ControllerSpec* spec = registry.Find(c.controller);
      if (!spec) {
        r.Fail("controller", "unknown controller '" + c.controller + "' (known: " + registry.Usages(", ") + ")");
      }
      c.controller_resolved = ResolveController(c.controller, *spec, path);
    }
    if (r.Has("label")) {
      if (label.empty()) r.Fail("label", "must not be empty");
      c.controller = label;
    }
    c.safety_resolved = IsYamlPath(c.safety) ? Resolve(c.safety, path) : c.safety;
    if (!seen.insert({c.controller, c.safety}).second) {
      r.Fail("controller", "'" + c.controller + "' with safety '" + c.safety +
                               "' is listed twice (a `label:` tells two entries apart)");
    }
    s.controllers.push_back(std::move(c));
  }
  if (episodes_override > 0) {
    s.episodes = s.sweep_episodes = episodes_override;
    for (SuiteController& c : s.controllers) c.sweep_episodes = 0;
  }

  // The base scenario, read by the scenario reader itself; its errors name both files.
  core::ScenarioConfig base;
  geometry::VertiportStructure structure;
  try {
    base = core::LoadScenarioConfig(s.scenario);
    structure = geometry::VertiportStructure::Load(base.vertiport_file);
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(path + ": scenario: " + e.what());
  }
  ScenarioVariant base_variant;
  base_variant.axis = "base";
  base_variant.config = base;
  base_variant.episodes = s.episodes;
  base_variant.all_controllers = true;
  CheckCell(base_variant, structure, path + ": scenario");
  s.variants.push_back(base_variant);

  if (top.Has("sweeps")) {
    const YAML::Node sweeps = top.Node("sweeps");
    if (!sweeps.IsMap()) top.Fail("sweeps", "must be a mapping axis: [values]");
    for (const auto& kv : sweeps) {
      const std::string name = kv.first.as<std::string>();
      const std::string field = "sweeps." + name;
      const ScenarioAxis* axis = FindScenarioAxis(name);
      if (!axis) {
        std::string known;
        for (const ScenarioAxis& a : ScenarioAxes()) known += (known.empty() ? "" : ", ") + a.name;
        throw io::ConfigError(path + ": " + field + ": unknown axis (known: " + known + ")");
      }
      if (!kv.second.IsSequence() || kv.second.size() == 0) {
        throw io::ConfigError(path + ": " + field + ": must be a non-empty list of values");
      }
      std::set<double> values;
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        const std::string where = path + ": " + field + "[" + std::to_string(i) + "]";
        ScenarioVariant cell;
        cell.axis = name;
        cell.config = base;
        cell.episodes = s.sweep_episodes;
        const double v = ReadAxisValue(kv.second[i], where);
        ApplyScenarioAxis(*axis, v, where, &cell.config);
        if (!values.insert(v).second) throw io::ConfigError(where + ": value listed twice");
        cell.value = FormatAxisValue(*axis, v);
        CheckCell(cell, structure, where);
        s.variants.push_back(std::move(cell));
      }
    }
  }
  if (top.Has("points")) {
    const YAML::Node points = top.Node("points");
    if (!points.IsSequence()) top.Fail("points", "must be a list of {axis: value, ...}");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::string field = path + ": points[" + std::to_string(i) + "]";
      if (!points[i].IsMap() || points[i].size() == 0) {
        throw io::ConfigError(field + ": must be a non-empty mapping {axis: value, ...}");
      }
      ScenarioVariant cell;
      cell.config = base;
      cell.episodes = s.sweep_episodes;
      for (const auto& kv : points[i]) {
        const std::string name = kv.first.as<std::string>();
        const ScenarioAxis* axis = FindScenarioAxis(name);
        if (!axis) throw io::ConfigError(field + "." + name + ": unknown axis");
        const std::string where = field + "." + name;
        ApplyScenarioAxis(*axis, ReadAxisValue(kv.second, where), where, &cell.config);
        cell.axis += (cell.axis.empty() ? "" : "&") + name;
        cell.value += (cell.value.empty() ? "" : "&") + FormatAxisValue(*axis, axis->get(cell.config));
      }
      CheckCell(cell, structure, field);
      s.variants.push_back(std::move(cell));
    }
  }
  top.Finish();
  bool any_sweeping = false;
  for (const SuiteController& c : s.controllers) any_sweeping |= c.sweeps;
  if (s.variants.size() > 1 && !any_sweeping) {
    top.Fail("controllers", "no controller has sweeps: true, so the sweeps and points would be empty");
  }
  return s;
}

}  // namespace vp::bench
