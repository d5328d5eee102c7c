#include "core/scenario.h"

#include "base/param_table.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

namespace vp::core {
namespace {

using io::kNoBound;
using K = io::ParamKind;
using Param = io::Param<ScenarioConfig>;

Param Real(const char* name, const char* unit, double lo, bool lo_open, double hi, bool hi_open,
           double* (*access)(ScenarioConfig*), const char* doc, const char* alias = nullptr,
           std::string rule = "") {
  Param p = io::Field(name, K::kReal, unit, lo, lo_open, hi, hi_open, access, doc, std::move(rule));
  p.alias = alias;
  return p;
}
Param Positive(const char* name, const char* unit, double* (*access)(ScenarioConfig*),
               const char* doc, const char* alias = nullptr) {
  return Real(name, unit, 0.0, true, kNoBound, true, access, doc, alias);
}
Param NonNegative(const char* name, const char* unit, double* (*access)(ScenarioConfig*),
                  const char* doc, const char* alias = nullptr) {
  return Real(name, unit, 0.0, false, kNoBound, true, access, doc, alias);
}
Param Finite(const char* name, const char* unit, double* (*access)(ScenarioConfig*),
             const char* doc, const char* alias) {
  return Real(name, unit, -kNoBound, false, kNoBound, false, access, doc, alias);
}
Param Count(const char* name, int lo, int hi, int* (*access)(ScenarioConfig*), const char* doc,
            const char* alias = nullptr) {
  Param p = io::Field(name, K::kInt, "", lo, false, hi, false, access, doc);
  p.alias = alias;
  return p;
}

// The one list of the scenario's fields, in the order of the shipped files: the YAML reader,
// ScenarioConfig::Validate, the flat `name=value` overrides (Python keyword arguments, by
// alias) and the summary.json echo. A dotted name is a field of a nested mapping.
const std::vector<Param>& Params() {
  static const std::vector<Param> params = [] {
    Param vertiport = io::Field("vertiport", K::kText, "", 0, false, 0, false,
                                &ScenarioConfig::vertiport_file,
                                "vertiport file, relative to the scenario file");
    vertiport.required = true;
    Param unit = io::Choice<ScenarioConfig>(
        "reward.unit", {"step", "second"},
        "limit, step and progress: per step as written, or rates per second (times dt)",
        [](const ScenarioConfig& c) {
          return nlohmann::json(c.reward.unit == RewardUnit::kPerSecond ? "second" : "step");
        },
        [](ScenarioConfig* c, const nlohmann::json& v) {
          c->reward.unit = v == "second" ? RewardUnit::kPerSecond : RewardUnit::kPerStep;
        },
        "must be step or second");
    Param boundary_per = io::Choice<ScenarioConfig>(
        "reward.boundary_per", {"step", "exit"},
        "boundary penalty every step outside the airspace, or once per exit",
        [](const ScenarioConfig& c) {
          return nlohmann::json(c.reward.boundary_per == BoundaryPenalty::kOnExit ? "exit" : "step");
        },
        [](ScenarioConfig* c, const nlohmann::json& v) {
          c->reward.boundary_per = v == "exit" ? BoundaryPenalty::kOnExit : BoundaryPenalty::kEveryStep;
        },
        "must be step or exit");
    return std::vector<Param>{
        io::Field("name", K::kText, "", 0, false, 0, false, &ScenarioConfig::name, "scenario name"),
        vertiport,
        io::Field("seed", K::kUint64, "", 0, false, 0, false, &ScenarioConfig::seed,
                  "default episode seed (the CLI's --seed overrides)"),
        Positive("dt", "s", [](ScenarioConfig* c) { return &c->dt; }, "control period"),
        Count("horizon_steps", 1, 1000000, [](ScenarioConfig* c) { return &c->horizon_steps; },
              "steps per episode"),
        io::Vec3Field("airspace.lo", "m", -kNoBound, kNoBound, &ScenarioConfig::airspace_lo,
                      "lowest corner UAV centres must stay above"),
        io::Vec3Field("airspace.hi", "m", -kNoBound, kNoBound, &ScenarioConfig::airspace_hi,
                      "highest corner"),
        Count("uav.count", 1, 1000, [](ScenarioConfig* c) { return &c->num_uavs; }, "UAVs",
              "num_uavs"),
        Positive("uav.radius", "m", [](ScenarioConfig* c) { return &c->uav_radius; }, "UAV sphere",
                 "uav_radius"),
        Positive("uav.v_max", "m/s", [](ScenarioConfig* c) { return &c->v_max; }, "speed limit",
                 "v_max"),
        Positive("uav.a_max", "m/s^2", [](ScenarioConfig* c) { return &c->a_max; },
                 "acceleration limit", "a_max"),
        Real("uav.landing_probability", "1", 0.0, false, 1.0, false,
             [](ScenarioConfig* c) { return &c->landing_probability; },
             "chance that a UAV's mission is a landing", "landing_probability"),
        NonNegative("uav.start_radius", "m", [](ScenarioConfig* c) { return &c->start_radius; },
                    "0: the paper's missions; > 0: each UAV starts within this distance of its "
                    "destination (training curriculum)", "start_radius"),
        Count("nce.count", 0, 1000, [](ScenarioConfig* c) { return &c->num_nces; },
              "non-cooperative entities", "num_nces"),
        Positive("nce.radius", "m", [](ScenarioConfig* c) { return &c->nce_radius; }, "NCE sphere",
                 "nce_radius"),
        NonNegative("nce.speed", "m/s", [](ScenarioConfig* c) { return &c->nce_speed; },
                    "random waypoint speed", "nce_speed"),
        NonNegative("delta", "m", [](ScenarioConfig* c) { return &c->delta; }, "collision margin"),
        Positive("eps_dis", "m", [](ScenarioConfig* c) { return &c->eps_dis; }, "success distance"),
        Positive("eps_spd", "m/s", [](ScenarioConfig* c) { return &c->eps_spd; }, "success speed"),
        Positive("sensing_range", "m", [](ScenarioConfig* c) { return &c->sensing_range; },
                 "surface distance within which controllers without a range of their own observe "
                 "entities (a learned policy keeps its trained range)"),
        Finite("reward.success", "", [](ScenarioConfig* c) { return &c->reward.success; },
               "on the step the mission succeeds", "reward_success"),
        Finite("reward.collision", "", [](ScenarioConfig* c) { return &c->reward.collision; },
               "on the step the UAV collides", "reward_collision"),
        Finite("reward.boundary", "", [](ScenarioConfig* c) { return &c->reward.boundary; },
               "outside the airspace (every step or once per exit: boundary_per)",
               "reward_boundary"),
        boundary_per,
        Finite("reward.limit", "", [](ScenarioConfig* c) { return &c->reward.limit; },
               "commanded |a| > a_max or |v| > v_max", "reward_limit"),
        Finite("reward.step", "", [](ScenarioConfig* c) { return &c->reward.step; },
               "every step of an active mission", "reward_step"),
        Finite("reward.progress", "", [](ScenarioConfig* c) { return &c->reward.progress; },
               "the distance to the destination decreased", "reward_progress"),
        unit,
        Real("link.latency_ms", "ms", 0.0, false, 1e6, false,
             [](ScenarioConfig* c) { return &c->link.latency_ms; },
             "mean one-way delay of an update or a command", "link_latency_ms",
             "must be in [0, 1e6]"),
        Real("link.jitter_ms", "ms", 0.0, false, 1e6, false,
             [](ScenarioConfig* c) { return &c->link.jitter_ms; },
             "spread of the delay around latency_ms", "link_jitter_ms", "must be in [0, 1e6]"),
        Real("link.loss", "1", 0.0, false, 1.0, true, [](ScenarioConfig* c) { return &c->link.loss; },
             "probability that an update or a command is lost", "link_loss"),
    };
  }();
  return params;
}

// The cross-field rule the bounds cannot say (field "airspace"); "" when it holds.
std::string AirspaceProblem(const ScenarioConfig& c) {
  if (!(c.airspace_lo.cwiseAbs().maxCoeff() <= 1e4 && c.airspace_hi.cwiseAbs().maxCoeff() <= 1e4)) {
    return "coordinates must be within 1e4 m of the origin";
  }
  for (int i = 0; i < 3; ++i) {
    if (!(c.airspace_lo[i] < c.airspace_hi[i])) return "lo must be below hi on every axis";
  }
  return "";
}

// The flat name of a numeric field (its alias, or its name when it is not nested), or "".
std::string FlatName(const Param& p) {
  if (p.kind != K::kReal && p.kind != K::kInt) return "";
  if (p.alias != nullptr) return p.alias;
  return std::string(p.name).find('.') == std::string::npos ? p.name : "";
}

}  // namespace

void ScenarioConfig::Validate() const {
  io::CheckParams(Params(), *this);
  const std::string airspace = AirspaceProblem(*this);
  if (!airspace.empty()) throw io::ConfigError("airspace: " + airspace);
}

std::string ScenarioParamsMarkdown() { return io::ParamsMarkdown(Params(), {{"default", ScenarioConfig()}}); }

nlohmann::json ScenarioParamsJson(const ScenarioConfig& config) {
  return io::ParamsJson(Params(), config);
}

const std::vector<std::string>& ScenarioOverrideNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Param& p : Params()) {
      if (!FlatName(p).empty()) n.push_back(FlatName(p));
    }
    return n;
  }();
  return names;
}

void SetScenarioField(ScenarioConfig* config, const std::string& flat_name, double value,
                      const std::string& where) {
  for (const Param& p : Params()) {
    if (FlatName(p) != flat_name) continue;
    const std::string v = io::NumberText(value);
    if (!std::isfinite(value)) throw io::ConfigError(where + ": value " + v + " is not finite");
    if (p.kind == K::kInt) {
      if (value != std::floor(value) || !io::InInterval(value, p.lo, p.lo_open, p.hi, p.hi_open)) {
        throw io::ConfigError(where + ": value " + v + " must be an integer in " +
                              io::IntervalText(p.lo, p.lo_open, p.hi, p.hi_open));
      }
      p.set(config, static_cast<int>(value));
      return;
    }
    if (!io::InInterval(value, p.lo, p.lo_open, p.hi, p.hi_open)) {
      throw io::ConfigError(where + ": value " + v + " " + io::RuleText(p));
    }
    p.set(config, value);
    return;
  }
  throw io::ConfigError(where + ": unknown (known: " + io::JoinText(ScenarioOverrideNames(), ", ") + ")");
}

ScenarioConfig LoadScenarioConfig(const std::string& path) {
  io::MapReader top(io::LoadYamlFile(path), path);
  ScenarioConfig c;
  io::ReadParams(Params(), &top, &c);
  top.Finish();
  const std::string airspace = AirspaceProblem(c);
  if (!airspace.empty()) top.Fail("airspace", airspace);

  // The vertiport path is relative to the scenario file, so scenarios work from any directory.
  std::filesystem::path v(c.vertiport_file);
  if (v.is_relative()) v = std::filesystem::path(path).parent_path() / v;
  c.vertiport_file = v.lexically_normal().string();
  return c;
}

Model::Model(ScenarioConfig config, geometry::VertiportStructure structure)
    : config_(std::move(config)), structure_(std::move(structure)) {
  const std::string where = "scenario '" + config_.name + "'";
  try {
    config_.Validate();  // a config built in code gets the file's checks
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(where + ": " + e.what());
  }
  const int pads = static_cast<int>(structure_.pads().size());
  const int points = static_cast<int>(structure_.region_points().size());
  // Every UAV uses one pad (start or end) and one region-A point: SPEC section 2.
  if (config_.num_uavs > pads) {
    throw io::ConfigError(where + ": uav.count: value " + std::to_string(config_.num_uavs) +
                          " exceeds the " + std::to_string(pads) + " pads of the vertiport");
  }
  if (config_.num_uavs > points) {
    throw io::ConfigError(where + ": uav.count: value " + std::to_string(config_.num_uavs) +
                          " exceeds the " + std::to_string(points) + " points of region A");
  }
  for (const Vec3& p : structure_.region_points()) {
    if (!config_.InAirspace(p)) throw io::ConfigError(where + ": region A point lies outside the airspace");
  }
  for (const auto& pad : structure_.pads()) {
    if (!config_.InAirspace(pad.landing_point)) {
      throw io::ConfigError(where + ": a landing point lies outside the airspace");
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (config_.airspace_hi[i] - config_.airspace_lo[i] <= 2.0 * config_.nce_radius) {
      throw io::ConfigError(where + ": nce.radius: the airspace is too small for the NCEs");
    }
  }
}

Model Model::Load(const std::string& scenario_path) {
  ScenarioConfig config = LoadScenarioConfig(scenario_path);
  geometry::VertiportStructure structure =
      geometry::VertiportStructure::Load(config.vertiport_file);
  try {
    return Model(std::move(config), std::move(structure));
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(scenario_path + ": " + e.what());  // name the file too
  }
}

}  // namespace vp::core
