#pragma once
/// The immutable scenario model: every parameter of the paper's Table I and SPEC section 2,
/// plus the vertiport structure it flies around. Built once, shared (const) by the simulator,
/// every controller and every environment of a batch.

#include "geometry/vertiport_structure.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vp::core {

using geometry::Vec3;

/// How the dense terms of eq. 3 (limit, step, progress) are counted.
enum class RewardUnit : std::uint8_t {
  kPerStep,    ///< added every step as written (-2 per step: -20 per second of flight)
  kPerSecond,  ///< rates per second, multiplied by dt each step: the reading under which a
               ///< 6-UAV episode approaches the paper's Fig. 5 plateau near 500 (README)
};

/// When eq. 3's boundary penalty is paid.
enum class BoundaryPenalty : std::uint8_t {
  kEveryStep,  ///< every step the UAV centre is outside the airspace
  kOnExit,     ///< once per exit, on the step the UAV leaves (the paper's Fig. 5 text: "these
               ///< events do not end the episode, each incurs a strong negative penalty")
};

/// Reward constants of paper eq. 3, per UAV (success, collision, boundary: per event/step).
struct RewardConfig {
  double success = 100.0;     ///< on the step the mission succeeds
  double collision = -100.0;  ///< on the step the UAV collides (its mission ends)
  double boundary = -100.0;   ///< outside the airspace, when `boundary_per` says
  double limit = -1.0;        ///< commanded |a| > a_max or resulting |v| > v_max
  double step = -2.0;         ///< every step of an active mission
  double progress = 1.0;      ///< the distance to the destination decreased this step
  RewardUnit unit = RewardUnit::kPerStep;  ///< of limit, step and progress
  BoundaryPenalty boundary_per = BoundaryPenalty::kEveryStep;
};

/// The vertiport edge link: what a decentralised controller hears of the other
/// entities, and what an edge controller's commands go through. All zero: an ideal link,
/// bit-identical to flying without one.
struct LinkConfig {
  double latency_ms = 0.0;  ///< ms, mean one-way delay of an update or a command
  double jitter_ms = 0.0;   ///< ms, spread of the delay around latency_ms
  double loss = 0.0;        ///< probability in [0, 1) that an update or a command is lost
};

/// Plain config struct with the paper's defaults. Every field read from a scenario file is
/// declared once, in the parameter table of scenario.cc (YAML name, member, bounds, unit,
/// meaning), which reads the file, validates, sets the flat overrides and writes the echo.
struct ScenarioConfig {
  std::string name = "paper";
  std::string vertiport_file = "data/vertiport.yaml";  ///< resolved relative to the scenario file
  std::uint64_t seed = 1;       ///< default episode seed (the CLI's --seed overrides)

  double dt = 0.1;              ///< s, control period (10 Hz)
  int horizon_steps = 500;      ///< steps per episode (50 s)
  Vec3 airspace_lo{-5.0, -5.0, 0.0};  ///< m, UAV centres must stay inside
  Vec3 airspace_hi{5.0, 5.0, 5.0};

  int num_uavs = 6;
  double uav_radius = 0.1;      ///< m
  double v_max = 1.0;           ///< m/s
  double a_max = 1.0;           ///< m/s^2
  double landing_probability = 0.5;  ///< chance that a UAV's mission is a landing
  /// m; 0: the paper's missions (start at region A or at a pad); > 0: each UAV starts within
  /// this distance of its destination, clear of the structure (a training curriculum,
  /// TrainConfig::curriculum_radius).
  double start_radius = 0.0;

  int num_nces = 4;
  double nce_radius = 0.25;     ///< m
  double nce_speed = 0.1;       ///< m/s, random waypoint model

  double delta = 0.1;           ///< m, collision margin
  double eps_dis = 0.1;         ///< m, success distance
  double eps_spd = 0.2;         ///< m/s, success speed
  /// m, surface distance within which entities are observed, for every controller without a
  /// range of its own (Controller::SensingRange): the classical controllers' safety layer, the
  /// Python environments' observations, recorded demonstrations. A learned policy observes with
  /// the range it was trained with (stored in its file) whatever this says; summary.json's
  /// `sensing_range_m` states both.
  double sensing_range = 3.0;

  RewardConfig reward;
  LinkConfig link;

  /// Whether a UAV centre at p is inside the airspace box (faces included).
  bool InAirspace(const Vec3& p) const {
    return (p.array() >= airspace_lo.array()).all() && (p.array() <= airspace_hi.array()).all();
  }

  /// Throws io::ConfigError("<field>: value <v> <rule>") for the first field outside its
  /// bounds, or "airspace: <rule>" for a lo/hi pair that is not a box within 1e4 m.
  void Validate() const;
};

/// Reads a scenario file; throws io::ConfigError "<file>: <field>: <what>" naming the value.
ScenarioConfig LoadScenarioConfig(const std::string& path);

/// Every field of the table with its value, nested as in the file (summary.json
/// `scenario_params`; `vertiport` is the resolved path).
nlohmann::json ScenarioParamsJson(const ScenarioConfig& config);

/// The scenario keys as a Markdown table (`vertiport params --markdown scenario`).
std::string ScenarioParamsMarkdown();

/// Flat names of the numeric fields: nested ones by alias (num_uavs for uav.count, nce_speed,
/// reward_step, link_loss, ...), top-level ones by name (dt, sensing_range, ...).
const std::vector<std::string>& ScenarioOverrideNames();

/// Sets the numeric field `flat_name` to `value`, checked against its bounds; throws
/// io::ConfigError "<where>: value <v> <rule>" or "<where>: unknown (known: ...)".
void SetScenarioField(ScenarioConfig* config, const std::string& flat_name, double value,
                      const std::string& where);

/// Everything fixed for a run: config plus loaded structure and derived constants.
class Model {
 public:
  /// Validates cross-field constraints (more UAVs than pads or grid points, ...).
  Model(ScenarioConfig config, geometry::VertiportStructure structure);
  /// Loads the scenario and the vertiport file it names.
  static Model Load(const std::string& scenario_path);

  const ScenarioConfig& config() const { return config_; }
  const geometry::VertiportStructure& structure() const { return structure_; }
  int num_components() const { return static_cast<int>(structure_.components().size()); }

  /// UAV-structure collision threshold on the centre gap: r_uav + delta.
  double structure_threshold() const { return config_.uav_radius + config_.delta; }
  double uav_uav_threshold() const { return 2.0 * config_.uav_radius + config_.delta; }
  double uav_nce_threshold() const { return config_.uav_radius + config_.nce_radius + config_.delta; }

 private:
  ScenarioConfig config_;
  geometry::VertiportStructure structure_;
};

}  // namespace vp::core
