#include "core/scenario.h"

#include "core/base/config_reader.h"

#include <filesystem>

namespace vp::core {

ScenarioConfig LoadScenarioConfig(const std::string& path) {
  using io::Bound;
  io::MapReader top(io::LoadYamlFile(path), path);
  ScenarioConfig c;
  top.Read("name", &c.name);
  top.Require("vertiport", &c.vertiport_file);
  top.Read("seed", &c.seed);
  top.Read("dt", &c.dt, Bound::kPositive);
  top.Read("horizon_steps", &c.horizon_steps, 1, 1000000);

  if (top.Has("airspace")) {
    io::MapReader a = top.Child("airspace");
    a.Read("lo", &c.airspace_lo);
    a.Read("hi", &c.airspace_hi);
    a.Finish();
    if (!(c.airspace_lo.cwiseAbs().maxCoeff() <= 1e4 && c.airspace_hi.cwiseAbs().maxCoeff() <= 1e4)) {
      top.Fail("airspace", "coordinates must be within 1e4 m of the origin");
    }
    for (int i = 0; i < 3; ++i) {
      if (!(c.airspace_lo[i] < c.airspace_hi[i])) {
        top.Fail("airspace", "lo must be below hi on every axis");
      }
    }
  }
  if (top.Has("uav")) {
    io::MapReader u = top.Child("uav");
    u.Read("count", &c.num_uavs, 1, 1000);
    u.Read("radius", &c.uav_radius, Bound::kPositive);
    u.Read("v_max", &c.v_max, Bound::kPositive);
    u.Read("a_max", &c.a_max, Bound::kPositive);
    u.Read("landing_probability", &c.landing_probability, Bound::kNonNegative);
    if (c.landing_probability > 1.0) u.Fail("landing_probability", "must be in [0, 1]");
    u.Finish();
  }
  if (top.Has("nce")) {
    io::MapReader n = top.Child("nce");
    n.Read("count", &c.num_nces, 0, 1000);
    n.Read("radius", &c.nce_radius, Bound::kPositive);
    n.Read("speed", &c.nce_speed, Bound::kNonNegative);
    n.Finish();
  }
  top.Read("delta", &c.delta, Bound::kNonNegative);
  top.Read("eps_dis", &c.eps_dis, Bound::kPositive);
  top.Read("eps_spd", &c.eps_spd, Bound::kPositive);
  top.Read("sensing_range", &c.sensing_range, Bound::kPositive);
  if (top.Has("reward")) {
    io::MapReader r = top.Child("reward");
    r.Read("success", &c.reward.success);
    r.Read("collision", &c.reward.collision);
    r.Read("boundary", &c.reward.boundary);
    r.Read("limit", &c.reward.limit);
    r.Read("step", &c.reward.step);
    r.Read("progress", &c.reward.progress);
    std::string unit = "step";
    r.Read("unit", &unit);
    if (unit == "second") {
      c.reward.unit = RewardUnit::kPerSecond;
    } else if (unit != "step") {
      r.Fail("unit", "value '" + unit + "' must be step or second");
    }
    r.Finish();
  }
  if (top.Has("link")) {
    io::MapReader l = top.Child("link");
    l.Read("latency_ms", &c.link.latency_ms, Bound::kNonNegative);
    l.Read("jitter_ms", &c.link.jitter_ms, Bound::kNonNegative);
    l.Read("loss", &c.link.loss, Bound::kNonNegative);
    if (c.link.latency_ms > 1e6) l.Fail("latency_ms", "must be at most 1e6 ms");
    if (c.link.jitter_ms > 1e6) l.Fail("jitter_ms", "must be at most 1e6 ms");
    if (c.link.loss >= 1.0) l.Fail("loss", "must be in [0, 1)");
    l.Finish();
  }
  top.Finish();

  // The vertiport path is relative to the scenario file, so scenarios work from any directory.
  std::filesystem::path v(c.vertiport_file);
  if (v.is_relative()) v = std::filesystem::path(path).parent_path() / v;
  c.vertiport_file = v.lexically_normal().string();
  return c;
}

Model::Model(ScenarioConfig config, geometry::VertiportStructure structure)
    : config_(std::move(config)), structure_(std::move(structure)) {
  const std::string where = "scenario '" + config_.name + "'";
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
  auto inside = [&](const Vec3& p) {
    return (p.array() >= config_.airspace_lo.array()).all() &&
           (p.array() <= config_.airspace_hi.array()).all();
  };
  for (const Vec3& p : structure_.region_points()) {
    if (!inside(p)) throw io::ConfigError(where + ": region A point lies outside the airspace");
  }
  for (const auto& pad : structure_.pads()) {
    if (!inside(pad.landing_point)) {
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
