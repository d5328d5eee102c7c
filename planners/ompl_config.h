#pragma once
/// Configuration of the OMPL kinodynamic planners and of the controller that flies their plans.
/// A plain struct with in-class defaults; Validate() throws io::ConfigError naming the field and
/// the value. Every settable field is declared once, in the parameter table of ompl_config.cc
/// (name, member, bounds, unit, meaning), which reads `key=value`, validates, writes the help
/// and the summary.json echo. No OMPL headers here.

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vp::planners {

/// The OMPL control planners this testbed offers, in the order used in messages.
const std::vector<std::string>& KnownOmplPlanners();

/// "RRT, SST, KPIECE1, EST, PDST".
std::string KnownOmplPlannersText();

/// What a UAV without a plan flies.
enum class OmplFallback : std::uint8_t {
  kBrake,      ///< a = -v/dt, clipped to a_max
  kPotential,  ///< the potential-field controller
};

struct OmplConfig {
  // --- Planner and termination --------------------------------------------------------------
  std::string planner = "SST";        ///< one of KnownOmplPlanners()
  double time_budget_s = 0.08;        ///< wall-clock budget of one replan, s, > 0
  double initial_time_budget_s = 0.5; ///< budget of each UAV's pre-flight plan (BeginEpisode), s, > 0
  /// Iteration cap per plan (planner loop iterations), 0 = none. With a cap and a budget large
  /// enough never to expire, plans depend only on the seeds: reproducible on every machine.
  std::int64_t max_iterations = 0;
  /// Stop at the first exact solution (SST would otherwise refine until the budget expires).
  bool stop_on_first_solution = true;
  std::uint32_t ompl_seed = 42;       ///< process-wide OMPL seed, set once (see ompl_planner.h)

  // --- Validity ------------------------------------------------------------------------------
  double safety_margin = 0.05;        ///< m added to r + delta around the structure, >= 0
  double uav_margin = 0.1;            ///< m added to 2 r + delta between UAVs, >= 0
  double nce_margin = 0.1;            ///< m added to r + r_nce + delta around NCEs, >= 0
  /// A plan that starts inside a margin (but not in collision) has its margins grow linearly
  /// from 0 to full over this time, s >= 0, so the UAV can still plan its way out.
  double margin_ramp_s = 1.0;
  double nce_inflation_rate = 0.02;   ///< m/s: NCE prediction radius growth with prediction time
  double nce_inflation_max = 0.5;     ///< m: cap of that growth
  double plan_horizon_s = 40.0;       ///< longest plan, s, > 0 (also capped by the episode end)

  // --- Search --------------------------------------------------------------------------------
  int min_control_steps = 1;          ///< shortest constant-control segment, steps >= 1
  int max_control_steps = 10;         ///< longest, steps >= min_control_steps
  double goal_bias = 0.2;             ///< share of samples drawn from the goal region, [0, 1]
  /// Share of sampled controls that follow the route guide (state-aware samplers), [0, 1].
  double guide_fraction = 0.5;
  /// Share of sampled states drawn around the route rather than uniformly, [0, 1].
  double route_sample_fraction = 0.5;
  double velocity_weight = 0.5;       ///< s: weight of velocity in the state distance, > 0
  double sst_selection_radius = 0.2;  ///< SST's BestNear radius in the state distance, > 0
  double sst_pruning_radius = 0.1;    ///< SST's witness radius, > 0
  double approach_radius = 1.9;       ///< m from the spine axis of the side approach to covered pads
  double cruise_speed = 0.9;          ///< m/s of the route guide, (0, v_max]

  // --- Receding-horizon replanning and tracking ----------------------------------------------
  double nce_violation_tolerance = 0.03;  ///< m: re-predict an NCE deviating more from its prediction
  double deviation_tolerance = 0.05;  ///< m: replan when the UAV is this far from its plan
  /// Committed plans are re-checked every step with this share of the margins (hysteresis).
  double recheck_margin_scale = 0.5;
  int retry_interval_steps = 3;       ///< a UAV without a plan retries every N steps, >= 1
  /// A plan found in conflict only later than this is still flown while replanning fails, s.
  double keep_plan_s = 1.5;
  double position_gain = 2.0;         ///< 1/s^2: feedback on the plan's position
  double velocity_gain = 3.0;         ///< 1/s: feedback on the plan's velocity
  OmplFallback fallback = OmplFallback::kBrake;  ///< `fallback=brake|potential` without a plan

  /// Throws io::ConfigError("<field>: value <v> ...") for the first invalid field.
  void Validate() const;
};

/// Parses a controller name "ompl:<PLANNER>[,key=value...]", e.g. "ompl:SST" or
/// "ompl:RRT,time_budget_s=0.05,max_iterations=20000". Keys are OmplConfig field names.
/// Throws io::ConfigError for an unknown planner (listing the valid ones), an unknown key or a
/// bad value. The result is validated.
OmplConfig ParseOmplControllerName(const std::string& name);

/// Sets one field by name from text; throws io::ConfigError for unknown keys or bad values.
void SetOmplConfigField(const std::string& key, const std::string& value, OmplConfig* config);

/// Every settable field by name with its value (summary.json `controller_stats.ompl_params`).
nlohmann::json OmplParamsJson(const OmplConfig& config);

/// One line per settable field: name [unit] in bounds, default: meaning (for --help).
std::string OmplParamsHelp();
/// The same as a Markdown table (`vertiport params --markdown ompl`).
std::string OmplParamsMarkdown();

}  // namespace vp::planners
