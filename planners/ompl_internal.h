#pragma once
/// OMPL plumbing shared by ompl_planner.cc and ompl_benchmark.cc. Includes OMPL headers:
/// only planners/*.cc may include this file.

#include "planners/ompl_config.h"
#include "planners/ompl_planner.h"
#include "planners/ompl_world.h"

#include <ompl/base/Goal.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/Planner.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SpaceInformation.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace vp::planners::ompl_internal {

namespace ob = ompl::base;
namespace oc = ompl::control;

/// State layout of the space-time double integrator: [px, py, pz, vx, vy, vz, k].
constexpr int kStateDim = 7;
constexpr int kStepIndex = 6;

/// Everything the OMPL callbacks of one query read. The space information holds it by
/// shared_ptr, so a benchmark can swap the query between runs by assigning to it.
struct QueryContext {
  const core::Model* model = nullptr;
  const OmplConfig* config = nullptr;
  const SpaceTimeChecker* checker = nullptr;
  int start_step = 0;         ///< absolute step of k = 0
  int ramp_origin = 0;        ///< SpaceTimeChecker::RampOrigin of the start
  int max_steps = 400;        ///< states with k > max_steps are invalid
  core::Mission mission;
  DynamicObstacles obstacles;
  std::optional<RouteGuide> guide;
  double route_start_s = 0.0; ///< arc length of the start's projection on the route
  std::uint64_t seed = 0;
  std::uint64_t samplers_made = 0;  ///< so each sampler of a query gets its own stream
  /// The state most recently drawn by the state sampler or the goal (position, velocity):
  /// what the stateless control sampler steers by (see GuidedControlSampler).
  std::optional<std::pair<Vec3, Vec3>> last_target;

  /// A fresh 32-bit seed for the next sampler or planner of this query.
  std::uint32_t NextSeed();
};

/// Altitude at which mission routes pass over the structure, m.
double RouteAltitude(const core::Model& model, const OmplConfig& config);

/// Points `context` at `request` (route guide, obstacles, seed; sampler count reset).
void LoadQuery(const PlanRequest& request, const core::Model& model, const OmplConfig& config,
               const SpaceTimeChecker& checker, QueryContext* context);

/// State space, control space (with the guided samplers), propagator, validity checker and
/// position projection of the space-time double integrator. `max_plan_steps` bounds k.
oc::SpaceInformationPtr MakeSpaceInformation(const std::shared_ptr<QueryContext>& context,
                                             int max_plan_steps);

/// A planner by name (KnownOmplPlanners()), its own RNG seeded with `seed`, parameters from
/// `config`. Throws io::ConfigError for an unknown name.
ob::PlannerPtr MakePlanner(const oc::SpaceInformationPtr& si, const OmplConfig& config,
                           std::uint32_t seed);

/// Re-seeds the own RNG of a planner made by MakePlanner (benchmark runs, one seed per run).
void ReseedPlanner(const ob::PlannerPtr& planner, std::uint32_t seed);

/// The success rule of the mission in `context` as an OMPL goal region.
ob::GoalPtr MakeGoal(const oc::SpaceInformationPtr& si, const std::shared_ptr<QueryContext>& context);

/// Minimum plan duration (cost of a motion = its step count times dt).
ob::OptimizationObjectivePtr MakeDurationObjective(const oc::SpaceInformationPtr& si,
                                                   bool any_solution_is_enough);

void SetState(ob::State* state, const Vec3& p, const Vec3& v, int k);

/// Re-flies an OMPL control path step by step with core::IntegrateUav and checks that it meets
/// every state OMPL stored (exactly) and the validity rule at every step. Empty trajectory and
/// `error` set on a mismatch.
Trajectory ReplayPath(oc::PathControl& path, const QueryContext& context, std::string* error);

}  // namespace vp::planners::ompl_internal
