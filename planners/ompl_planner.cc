#include "planners/ompl_planner.h"

#include "base/config_reader.h"
#include "base/rng.h"
#include "core/simulator.h"
#include "planners/ompl_internal.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/ControlSampler.h>
#include <ompl/control/DirectedControlSampler.h>
#include <ompl/control/StatePropagator.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace vp::planners {
namespace ompl_internal {
namespace {

// Sampling shape. Noise on the guide's acceleration (share of a_max) keeps the tree from
// collapsing onto one rollout; route samples scatter around the route in position and velocity.
// Both shrink (to a fifth) over the last metre before the destination, where the goal region
// is small; a share of the route samples falls on that final approach.
constexpr double kGuideNoise = 0.25;
constexpr double kRouteSigmaP = 0.25;   // m
constexpr double kRouteSigmaV = 0.2;    // m/s
constexpr double kFinalApproach = 1.0;  // m
constexpr double kFinalApproachShare = 0.3;
constexpr double kProjectionCell = 0.25;  // m, KPIECE1/PDST/EST grid over positions
constexpr double kEstRange = 1.0;         // state-distance units

double NoiseScale(double distance_to_end) {
  return std::clamp(distance_to_end / kFinalApproach, 0.2, 1.0);
}

const double* Values(const ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
double* Values(ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
Vec3 PositionOf(const ob::State* s) { const double* x = Values(s); return Vec3(x[0], x[1], x[2]); }
Vec3 VelocityOf(const ob::State* s) { const double* x = Values(s); return Vec3(x[3], x[4], x[5]); }
int StepOf(const ob::State* s) { return static_cast<int>(Values(s)[kStepIndex]); }

Vec3 ControlOf(const oc::Control* c) {
  const double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
  return Vec3(u[0], u[1], u[2]);
}
void SetControl(oc::Control* c, const Vec3& a) {
  double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
  for (int i = 0; i < 3; ++i) u[i] = a[i];
}

Vec3 UniformBall(ompl::RNG* rng, double radius) {
  for (;;) {
    const Vec3 x(rng->uniformReal(-1.0, 1.0), rng->uniformReal(-1.0, 1.0), rng->uniformReal(-1.0, 1.0));
    if (x.squaredNorm() <= 1.0) return radius * x;
  }
}
Vec3 Gaussian3(ompl::RNG* rng, double sigma) {
  return Vec3(rng->gaussian(0.0, sigma), rng->gaussian(0.0, sigma), rng->gaussian(0.0, sigma));
}
Vec3 ClipNorm(const Vec3& x, double limit) {
  const double n = x.norm();
  return n > limit ? Vec3(x * (limit / n)) : x;
}
Vec3 ClampToBox(const Vec3& p, const Vec3& lo, const Vec3& hi) { return p.cwiseMax(lo).cwiseMin(hi); }

/// The route guide's command from (p, v), with noise, within a_max.
Vec3 GuidedAcceleration(const QueryContext& ctx, const Vec3& p, const Vec3& v, ompl::RNG* rng) {
  const double a_max = ctx.model->config().a_max;
  const Vec3 a = ctx.guide->Acceleration(p, v);
  const double sigma = kGuideNoise * a_max * NoiseScale((p - ctx.mission.destination).norm());
  return ClipNorm(a + Gaussian3(rng, sigma), a_max);
}

/// Constant acceleration that best brings (p, v) to (p_t, v_t) in `steps` steps: least squares
/// on the double-integrator end state with the state distance's velocity weight, clipped.
Vec3 SteeringAcceleration(const QueryContext& ctx, const Vec3& p, const Vec3& v, const Vec3& p_t,
                          const Vec3& v_t, unsigned steps) {
  const double T = steps * ctx.model->config().dt;
  const double w = ctx.config->velocity_weight;
  const double h = 0.5 * T * T;
  const Vec3 a = (h * (p_t - p - v * T) + w * w * T * (v_t - v)) / (h * h + w * w * T * T);
  return ClipNorm(a, ctx.model->config().a_max);
}

/// R^7 with the distance sqrt(|dp|^2 + w^2 |dv|^2): the step index k does not count, so nearby
/// states at other times are neighbours (the tree then prefers the earlier one, SST's cost).
class UavStateSpace : public ob::RealVectorStateSpace {
 public:
  UavStateSpace(const core::ScenarioConfig& c, double velocity_weight, int max_steps)
      : ob::RealVectorStateSpace(kStateDim), config_(c), w_(velocity_weight) {
    setName("UavSpaceTime");
    ob::RealVectorBounds b(kStateDim);
    for (int i = 0; i < 3; ++i) {
      b.setLow(i, c.airspace_lo[i]);
      b.setHigh(i, c.airspace_hi[i]);
      b.setLow(3 + i, -c.v_max);
      b.setHigh(3 + i, c.v_max);
    }
    b.setLow(kStepIndex, 0.0);
    b.setHigh(kStepIndex, std::max(1, max_steps));
    setBounds(b);
  }

  double distance(const ob::State* a, const ob::State* b) const override {
    const double* x = Values(a);
    const double* y = Values(b);
    double dp = 0.0, dv = 0.0;
    for (int i = 0; i < 3; ++i) {
      dp += (x[i] - y[i]) * (x[i] - y[i]);
      dv += (x[3 + i] - y[3 + i]) * (x[3 + i] - y[3 + i]);
    }
    return std::sqrt(dp + w_ * w_ * dv);
  }

  double getMaximumExtent() const override {
    const Vec3 box = config_.airspace_hi - config_.airspace_lo;
    return std::sqrt(box.squaredNorm() + w_ * w_ * 12.0 * config_.v_max * config_.v_max);
  }

  // OMPL 1.5.2's default projections for RealVector spaces are buggy for small spaces and
  // random for larger ones: project onto the position, on a fixed grid.
  void registerProjections() override;

 private:
  core::ScenarioConfig config_;
  double w_;
};

class PositionProjection : public ob::ProjectionEvaluator {
 public:
  PositionProjection(const ob::StateSpace* space, const core::ScenarioConfig& c)
      : ob::ProjectionEvaluator(space) {
    ob::RealVectorBounds b(3);
    for (int i = 0; i < 3; ++i) {
      b.setLow(i, c.airspace_lo[i]);
      b.setHigh(i, c.airspace_hi[i]);
    }
    setBounds(b);
    setCellSizes({kProjectionCell, kProjectionCell, kProjectionCell});
  }
  unsigned int getDimension() const override { return 3; }
  void project(const ob::State* state, Eigen::Ref<Eigen::VectorXd> projection) const override {
    const double* x = Values(state);
    projection[0] = x[0];
    projection[1] = x[1];
    projection[2] = x[2];
  }
};

void UavStateSpace::registerProjections() {
  registerDefaultProjection(std::make_shared<PositionProjection>(this, config_));
}

/// The simulator's own step: core::IntegrateUav, once per 0.1 s of `duration`.
class UavPropagator : public oc::StatePropagator {
 public:
  UavPropagator(oc::SpaceInformation* si, const core::ScenarioConfig& c) : oc::StatePropagator(si), config_(c) {}
  void propagate(const ob::State* state, const oc::Control* control, double duration,
                 ob::State* result) const override {
    // Read everything first: OMPL may pass the same state as input and result.
    Vec3 p = PositionOf(state), v = VelocityOf(state);
    const double k = Values(state)[kStepIndex];
    const Vec3 a = ControlOf(control);
    const long steps = std::lround(duration / config_.dt);
    for (long i = 0; i < steps; ++i) {
      const core::KinematicStep ks = core::IntegrateUav(config_, p, v, a);
      p = ks.p_next;
      v = ks.v_next;
    }
    double* out = Values(result);
    for (int i = 0; i < 3; ++i) {
      out[i] = p[i];
      out[3 + i] = v[i];
    }
    out[kStepIndex] = k + std::max(0L, steps);
  }

 private:
  core::ScenarioConfig config_;
};

class UavValidityChecker : public ob::StateValidityChecker {
 public:
  UavValidityChecker(ob::SpaceInformation* si, std::shared_ptr<QueryContext> ctx)
      : ob::StateValidityChecker(si), ctx_(std::move(ctx)) {}
  bool isValid(const ob::State* state) const override {
    const double k = Values(state)[kStepIndex];
    if (!(k >= 0.0 && k <= ctx_->max_steps)) return false;
    return ctx_->checker->IsValid(PositionOf(state), ctx_->start_step + static_cast<int>(k),
                                  ctx_->obstacles, ctx_->ramp_origin);
  }
  double clearance(const ob::State* state) const override {
    return ctx_->checker->Clearance(PositionOf(state), ctx_->start_step + StepOf(state), ctx_->obstacles);
  }

 private:
  std::shared_ptr<QueryContext> ctx_;
};

/// The simulator's success rule, evaluated with the same expression.
class UavGoal : public ob::GoalSampleableRegion {
 public:
  UavGoal(const ob::SpaceInformationPtr& si, std::shared_ptr<QueryContext> ctx)
      : ob::GoalSampleableRegion(si), ctx_(std::move(ctx)) {
    setThreshold(0.0);
    rng_.setLocalSeed(ctx_->NextSeed());
  }
  bool isSatisfied(const ob::State* st) const override {
    const core::ScenarioConfig& c = ctx_->model->config();
    return (PositionOf(st) - ctx_->mission.destination).norm() <= c.eps_dis &&
           VelocityOf(st).norm() <= c.eps_spd;
  }
  bool isSatisfied(const ob::State* st, double* distance) const override {
    if (distance) *distance = distanceGoal(st);
    return isSatisfied(st);
  }
  double distanceGoal(const ob::State* st) const override {
    const core::ScenarioConfig& c = ctx_->model->config();
    return (PositionOf(st) - ctx_->mission.destination).norm() +
           ctx_->config->velocity_weight * std::max(0.0, VelocityOf(st).norm() - c.eps_spd);
  }
  void sampleGoal(ob::State* st) const override {
    const core::ScenarioConfig& c = ctx_->model->config();
    const Vec3 p = ctx_->mission.destination + UniformBall(&rng_, 0.5 * c.eps_dis);
    const Vec3 v = UniformBall(&rng_, 0.5 * c.eps_spd);
    SetState(st, p, v, rng_.uniformInt(0, ctx_->max_steps));
    ctx_->last_target.emplace(p, v);
  }
  unsigned int maxSampleCount() const override { return std::numeric_limits<unsigned int>::max(); }

 private:
  std::shared_ptr<QueryContext> ctx_;
  mutable ompl::RNG rng_;
};

/// Controls: with probability guide_fraction the route guide's command (with noise), else
/// uniform in the a_max ball. KPIECE1 passes the state it extends. SST (1.5.2) does not: it
/// draws a target state, picks the best tree node within selection_radius of it (BestNear),
/// then calls sample(control) with no state. There the guide is evaluated at that last target
/// instead, which is within selection_radius of the node extended whenever the tree has reached
/// the target's neighbourhood, and the guide's command changes little over that distance.
class GuidedControlSampler : public oc::ControlSampler {
 public:
  GuidedControlSampler(const oc::ControlSpace* space, std::shared_ptr<QueryContext> ctx)
      : oc::ControlSampler(space), ctx_(std::move(ctx)) {
    rng_.setLocalSeed(ctx_->NextSeed());
  }
  void sample(oc::Control* control) override {
    if (ctx_->last_target && rng_.uniform01() < ctx_->config->guide_fraction) {
      const auto& [p, v] = *ctx_->last_target;
      SetControl(control, GuidedAcceleration(*ctx_, p, v, &rng_));
    } else {
      SampleUniform(control);
    }
  }
  void sample(oc::Control* control, const ob::State* state) override {
    sampleNext(control, nullptr, state);
  }
  void sampleNext(oc::Control* control, const oc::Control* /*previous*/) override { sample(control); }
  void sampleNext(oc::Control* control, const oc::Control* /*previous*/, const ob::State* state) override {
    if (rng_.uniform01() < ctx_->config->guide_fraction) {
      SetControl(control, GuidedAcceleration(*ctx_, PositionOf(state), VelocityOf(state), &rng_));
    } else {
      SampleUniform(control);
    }
  }

 private:
  void SampleUniform(oc::Control* control) {
    SetControl(control, UniformBall(&rng_, ctx_->model->config().a_max));
  }
  std::shared_ptr<QueryContext> ctx_;
};

/// Steering for RRT, EST and PDST: of a control that steers towards the target state and one
/// from the route guide (or uniform), the one whose propagated end is nearer the target wins.
class GuidedDirectedSampler : public oc::DirectedControlSampler {
 public:
  GuidedDirectedSampler(const oc::SpaceInformation* si, std::shared_ptr<QueryContext> ctx)
      : oc::DirectedControlSampler(si), ctx_(std::move(ctx)) {
    rng_.setLocalSeed(ctx_->NextSeed());
    scratch_ = si_->allocState();
    best_ = si_->allocState();
    candidate_ = si_->allocControl();
  }
  ~GuidedDirectedSampler() override {
    si_->freeState(scratch_);
    si_->freeState(best_);
    si_->freeControl(candidate_);
  }
  unsigned int sampleTo(oc::Control* control, const ob::State* source, ob::State* dest) override {
    return sampleTo(control, nullptr, source, dest);
  }
  unsigned int sampleTo(oc::Control* control, const oc::Control* /*previous*/, const ob::State* source,
                        ob::State* dest) override {
    const int lo = static_cast<int>(si_->getMinControlDuration());
    const int hi = static_cast<int>(si_->getMaxControlDuration());
    double best_d = std::numeric_limits<double>::infinity();
    unsigned int best_steps = 0;
    Vec3 best_a = Vec3::Zero();
    auto consider = [&](const Vec3& a, int steps) {
      SetControl(candidate_, a);
      const unsigned int n = si_->propagateWhileValid(source, candidate_, steps, scratch_);
      if (n == 0) return;
      const double d = si_->distance(scratch_, dest);
      if (d < best_d) {
        best_d = d;
        best_steps = n;
        best_a = a;
        si_->copyState(best_, scratch_);
      }
    };
    const int steps = rng_.uniformInt(lo, hi);
    consider(SteeringAcceleration(*ctx_, PositionOf(source), VelocityOf(source), PositionOf(dest),
                                  VelocityOf(dest), steps),
             steps);
    if (rng_.uniform01() < ctx_->config->guide_fraction) {
      consider(GuidedAcceleration(*ctx_, PositionOf(source), VelocityOf(source), &rng_), rng_.uniformInt(lo, hi));
    } else {
      consider(UniformBall(&rng_, ctx_->model->config().a_max), rng_.uniformInt(lo, hi));
    }
    if (best_steps == 0) return 0;
    SetControl(control, best_a);
    si_->copyState(dest, best_);
    return best_steps;
  }

 private:
  std::shared_ptr<QueryContext> ctx_;
  ompl::RNG rng_;
  ob::State* scratch_;
  ob::State* best_;
  oc::Control* candidate_;
};

/// State samples: with probability route_sample_fraction around the route ahead of the start
/// (position and the guide's velocity, with noise), else uniform over the airspace and speeds.
class RouteStateSampler : public ob::StateSampler {
 public:
  RouteStateSampler(const ob::StateSpace* space, std::shared_ptr<QueryContext> ctx)
      : ob::StateSampler(space), ctx_(std::move(ctx)) {
    rng_.setLocalSeed(ctx_->NextSeed());
  }
  void sampleUniform(ob::State* state) override {
    const core::ScenarioConfig& c = ctx_->model->config();
    Vec3 p, v;
    if (ctx_->guide && rng_.uniform01() < ctx_->config->route_sample_fraction) {
      const double end = ctx_->guide->length();
      const double from = rng_.uniform01() < kFinalApproachShare
                              ? std::max(ctx_->route_start_s, end - kFinalApproach)
                              : ctx_->route_start_s;
      const double s = rng_.uniformReal(from, end);
      const double scale = NoiseScale(end - s);
      p = ctx_->guide->PointAt(s) + Gaussian3(&rng_, scale * kRouteSigmaP);
      v = ctx_->guide->DirectionAt(s) * ctx_->guide->SpeedAt(s) + Gaussian3(&rng_, scale * kRouteSigmaV);
    } else {
      for (int i = 0; i < 3; ++i) p[i] = rng_.uniformReal(c.airspace_lo[i], c.airspace_hi[i]);
      v = UniformBall(&rng_, c.v_max);
    }
    Set(state, p, v, rng_.uniformInt(0, ctx_->max_steps));
    ctx_->last_target.emplace(PositionOf(state), VelocityOf(state));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const double dv = distance / ctx_->config->velocity_weight;
    Vec3 p = PositionOf(near), v = VelocityOf(near);
    for (int i = 0; i < 3; ++i) {
      p[i] += rng_.uniformReal(-distance, distance);
      v[i] += rng_.uniformReal(-dv, dv);
    }
    Set(state, p, v, StepOf(near));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    Set(state, PositionOf(mean) + Gaussian3(&rng_, std_dev),
        VelocityOf(mean) + Gaussian3(&rng_, std_dev / ctx_->config->velocity_weight), StepOf(mean));
  }

 private:
  void Set(ob::State* state, const Vec3& p, const Vec3& v, int k) const {
    const core::ScenarioConfig& c = ctx_->model->config();
    SetState(state, ClampToBox(p, c.airspace_lo, c.airspace_hi), ClipNorm(v, c.v_max), k);
  }
  std::shared_ptr<QueryContext> ctx_;
};

class DurationObjective : public ob::OptimizationObjective {
 public:
  DurationObjective(const ob::SpaceInformationPtr& si, double dt) : ob::OptimizationObjective(si), dt_(dt) {
    description_ = "plan duration (s)";
  }
  ob::Cost stateCost(const ob::State*) const override { return identityCost(); }
  ob::Cost motionCost(const ob::State* a, const ob::State* b) const override {
    return ob::Cost(std::abs(StepOf(b) - StepOf(a)) * dt_);
  }

 private:
  double dt_;
};

class Reseedable {
 public:
  virtual ~Reseedable() = default;
  virtual void Reseed(std::uint32_t seed) = 0;
};

/// A control planner whose own RNG is seeded per query (rng_ is protected in all five).
template <class P>
class Seeded final : public P, public Reseedable {
 public:
  Seeded(const oc::SpaceInformationPtr& si, std::uint32_t seed) : P(si) { Reseed(seed); }
  void Reseed(std::uint32_t seed) override { this->rng_.setLocalSeed(seed); }
};

/// OMPL 1.5's SST::freeMemory() (run by clear() and ~SST) deletes its witnesses without freeing
/// the state and control that each one's Motion(si) constructor allocated: about a thousand
/// leaked per plan, which LeakSanitizer reports and a long `run` accumulates. This frees them
/// first; SST reads a witness's own state nowhere else (its distances use the representative's).
class WitnessFreeingSst : public oc::SST {
 public:
  using oc::SST::SST;
  ~WitnessFreeingSst() override { FreeWitnessStates(); }
  void clear() override {
    FreeWitnessStates();
    oc::SST::clear();
  }

 private:
  void FreeWitnessStates() {
    if (!witnesses_) return;
    std::vector<Motion*> witnesses;
    witnesses_->list(witnesses);
    for (Motion* w : witnesses) {
      if (w->state_) si_->freeState(w->state_);
      if (w->control_) siC_->freeControl(w->control_);
      w->state_ = nullptr;
      w->control_ = nullptr;
    }
  }
};

}  // namespace

std::uint32_t QueryContext::NextSeed() {
  const auto s = static_cast<std::uint32_t>(core::DeriveSeed(seed, ++samplers_made, 0x0A11CE));
  return s == 0 ? 1u : s;
}

void SetState(ob::State* state, const Vec3& p, const Vec3& v, int k) {
  double* x = Values(state);
  for (int i = 0; i < 3; ++i) {
    x[i] = p[i];
    x[3 + i] = v[i];
  }
  x[kStepIndex] = k;
}

oc::SpaceInformationPtr MakeSpaceInformation(const std::shared_ptr<QueryContext>& ctx, int max_plan_steps) {
  const core::ScenarioConfig& c = ctx->model->config();
  const OmplConfig& config = *ctx->config;
  auto space = std::make_shared<UavStateSpace>(c, config.velocity_weight, max_plan_steps);
  space->setStateSamplerAllocator(
      [ctx](const ob::StateSpace* s) { return std::make_shared<RouteStateSampler>(s, ctx); });
  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, 3);
  ob::RealVectorBounds bounds(3);
  bounds.setLow(-c.a_max);
  bounds.setHigh(c.a_max);
  controls->setBounds(bounds);
  controls->setControlSamplerAllocator(
      [ctx](const oc::ControlSpace* cs) { return std::make_shared<GuidedControlSampler>(cs, ctx); });

  auto si = std::make_shared<oc::SpaceInformation>(space, controls);
  si->setStateValidityChecker(std::make_shared<UavValidityChecker>(si.get(), ctx));
  si->setStatePropagator(std::make_shared<UavPropagator>(si.get(), c));
  si->setPropagationStepSize(c.dt);
  si->setMinMaxControlDuration(config.min_control_steps, config.max_control_steps);
  si->setDirectedControlSamplerAllocator(
      [ctx](const oc::SpaceInformation* s) { return std::make_shared<GuidedDirectedSampler>(s, ctx); });
  si->setup();
  return si;
}

ob::PlannerPtr MakePlanner(const oc::SpaceInformationPtr& si, const OmplConfig& config, std::uint32_t seed) {
  const std::string& name = config.planner;
  if (name == "RRT") {
    auto p = std::make_shared<Seeded<oc::RRT>>(si, seed);
    p->setGoalBias(config.goal_bias);
    return p;
  }
  if (name == "SST") {
    auto p = std::make_shared<Seeded<WitnessFreeingSst>>(si, seed);
    p->setGoalBias(config.goal_bias);
    p->setSelectionRadius(config.sst_selection_radius);
    p->setPruningRadius(config.sst_pruning_radius);
    return p;
  }
  if (name == "KPIECE1") {
    auto p = std::make_shared<Seeded<oc::KPIECE1>>(si, seed);
    p->setGoalBias(config.goal_bias);
    return p;
  }
  if (name == "EST") {
    auto p = std::make_shared<Seeded<oc::EST>>(si, seed);
    p->setGoalBias(config.goal_bias);
    p->setRange(kEstRange);
    return p;
  }
  if (name == "PDST") {
    auto p = std::make_shared<Seeded<oc::PDST>>(si, seed);
    p->setGoalBias(config.goal_bias);
    return p;
  }
  throw io::ConfigError("planner: value '" + name + "' is not a known OMPL planner (known: " +
                        KnownOmplPlannersText() + ")");
}

void ReseedPlanner(const ob::PlannerPtr& planner, std::uint32_t seed) {
  auto* p = dynamic_cast<Reseedable*>(planner.get());
  assert(p != nullptr && "planner not made by MakePlanner");
  p->Reseed(seed);
}

ob::GoalPtr MakeGoal(const oc::SpaceInformationPtr& si, const std::shared_ptr<QueryContext>& ctx) {
  return std::make_shared<UavGoal>(si, ctx);
}

ob::OptimizationObjectivePtr MakeDurationObjective(const oc::SpaceInformationPtr& si,
                                                   bool any_solution_is_enough) {
  auto objective = std::make_shared<DurationObjective>(si, si->getPropagationStepSize());
  // SST stops as soon as a solution's cost is below the threshold; otherwise it refines.
  objective->setCostThreshold(ob::Cost(any_solution_is_enough ? std::numeric_limits<double>::max() : 0.0));
  return objective;
}

double RouteAltitude(const core::Model& model, const OmplConfig& config) {
  // Routes pass over the structure this much above the safety margin.
  constexpr double kRouteAltitudeClearance = 0.3;  // m
  return SafeAltitude(model, config.safety_margin + kRouteAltitudeClearance);
}

void LoadQuery(const PlanRequest& r, const core::Model& model, const OmplConfig& config,
               const SpaceTimeChecker& checker, QueryContext* q) {
  q->model = &model;
  q->config = &config;
  q->checker = &checker;
  q->start_step = r.start_step;
  q->ramp_origin = checker.RampOrigin(r.p, r.start_step, r.obstacles);
  q->max_steps = r.max_steps;
  q->mission = r.mission;
  q->obstacles = r.obstacles;
  q->guide.emplace(MissionRoute(model, r.mission, config.approach_radius, RouteAltitude(model, config)),
                   model.config(), config.cruise_speed);
  q->route_start_s = q->guide->Project(r.p);
  q->seed = r.seed;
  q->samplers_made = 0;
  q->last_target.reset();
}

Trajectory ReplayPath(oc::PathControl& path, const QueryContext& ctx, std::string* error) {
  const core::ScenarioConfig& c = ctx.model->config();
  const auto& states = path.getStates();
  const auto& controls = path.getControls();
  const auto& durations = path.getControlDurations();
  Trajectory t;
  t.start_step = ctx.start_step;
  t.ramp_origin = ctx.ramp_origin;
  Vec3 p = PositionOf(states.front()), v = VelocityOf(states.front());
  t.p.push_back(p);
  t.v.push_back(v);
  auto fail = [&](const std::string& what) {
    *error = what;
    return Trajectory{};
  };
  for (std::size_t i = 0; i < controls.size(); ++i) {
    const Vec3 a = ControlOf(controls[i]);
    const long steps = std::lround(durations[i] / c.dt);
    for (long s = 0; s < steps; ++s) {
      const core::KinematicStep ks = core::IntegrateUav(c, p, v, a);
      p = ks.p_next;
      v = ks.v_next;
      t.p.push_back(p);
      t.v.push_back(v);
      t.a.push_back(a);
      const int step = t.end_step();
      if (!ctx.checker->IsValid(p, step, ctx.obstacles, ctx.ramp_origin)) {
        std::ostringstream m;
        m << "replayed path invalid at step " << step << " p=(" << p.transpose() << ")";
        return fail(m.str());
      }
    }
    if (PositionOf(states[i + 1]) != p || VelocityOf(states[i + 1]) != v) {
      return fail("replayed path departs from OMPL's states after control " + std::to_string(i));
    }
  }
  t.reaches_goal = (p - ctx.mission.destination).norm() <= c.eps_dis && v.norm() <= c.eps_spd;
  if (!t.reaches_goal) return fail("replayed path does not end in the goal region");
  return t;
}

}  // namespace ompl_internal

using namespace ompl_internal;

std::uint32_t EnsureOmplSeeded(std::uint32_t seed) {
  // Function-local static: runs once, thread-safe, and before the first OMPL RNG as long as
  // every OMPL user in this code base calls it first (KinodynamicPlanner, the benchmark).
  static const std::uint32_t in_force = [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed == 0 ? 1u : seed);
    return seed == 0 ? 1u : seed;
  }();
  return in_force;
}

Margins MarginsOf(const core::Model& model, const OmplConfig& config) {
  return Margins{config.safety_margin, config.uav_margin,
                 static_cast<int>(std::lround(config.margin_ramp_s / model.config().dt))};
}

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kApproximate: return "approximate";
    case PlanStatus::kNoSolution: return "no_solution";
    case PlanStatus::kInvalidStart: return "invalid_start";
    case PlanStatus::kInvalidGoal: return "invalid_goal";
    case PlanStatus::kError: return "error";
  }
  return "?";
}

struct KinodynamicPlanner::Impl {
  Impl(const core::Model& m, const OmplConfig& c)
      : model(&m),
        config(c),
        margins(MarginsOf(m, c)),
        occupancy(m.structure(), CheckerOccupancyOptions(m, margins)),
        checker(m, occupancy, margins),
        context(std::make_shared<QueryContext>()) {}

  const core::Model* model;
  OmplConfig config;
  Margins margins;
  geometry::StructureOccupancy occupancy;
  SpaceTimeChecker checker;
  std::shared_ptr<QueryContext> context;
};

KinodynamicPlanner::KinodynamicPlanner(const core::Model& model, const OmplConfig& config) {
  config.Validate();
  EnsureOmplSeeded(config.ompl_seed);
  impl_ = std::make_unique<Impl>(model, config);
}

KinodynamicPlanner::~KinodynamicPlanner() = default;

const OmplConfig& KinodynamicPlanner::config() const { return impl_->config; }
const SpaceTimeChecker& KinodynamicPlanner::checker() const { return impl_->checker; }

PlanResult KinodynamicPlanner::Plan(const PlanRequest& r) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  PlanResult out;
  const core::ScenarioConfig& c = impl_->model->config();
  const SpaceTimeChecker& checker = impl_->checker;
  auto finish = [&](PlanStatus status, std::string message) {
    out.status = status;
    out.message = std::move(message);
    out.time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return out;
  };
  auto point = [](const Vec3& x) {
    std::ostringstream s;
    s << "(" << x.x() << ", " << x.y() << ", " << x.z() << ")";
    return s.str();
  };

  if (!(r.time_budget_s > 0.0) || !std::isfinite(r.time_budget_s)) {
    return finish(PlanStatus::kError, "time budget " + std::to_string(r.time_budget_s) + " s must be > 0");
  }
  if (r.max_iterations < 0) {
    return finish(PlanStatus::kError, "iteration cap " + std::to_string(r.max_iterations) + " must be >= 0");
  }
  if (r.max_steps < 1) return finish(PlanStatus::kNoSolution, "no steps left before the horizon");
  if (!(r.p.allFinite() && r.v.allFinite()) || r.v.norm() > c.v_max * (1.0 + 1e-9) ||
      !checker.IsValid(r.p, r.start_step, r.obstacles, r.start_step)) {
    return finish(PlanStatus::kInvalidStart, "start " + point(r.p) + " at step " +
                                                 std::to_string(r.start_step) + " is in collision or out of bounds");
  }
  const Vec3& dest = r.mission.destination;
  if (!dest.allFinite() || !checker.InAirspace(dest) ||
      !checker.StructureValid(dest, impl_->margins.structure)) {
    const geometry::StructureDistance sd = impl_->model->structure().PointDistance(dest);
    const std::string near = sd.component >= 0 ? impl_->model->structure().components()[sd.component].name : "?";
    return finish(PlanStatus::kInvalidGoal,
                  "destination " + point(dest) + " is outside the airspace or within " +
                      std::to_string(impl_->model->structure_threshold() + impl_->margins.structure) +
                      " m of the structure (nearest: " + near + ")");
  }

  std::int64_t iterations = 0;
  try {
    LoadQuery(r, *impl_->model, impl_->config, impl_->checker, impl_->context.get());
    const oc::SpaceInformationPtr si = MakeSpaceInformation(impl_->context, r.max_steps);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> start(si);
    SetState(start.get(), r.p, r.v, 0);
    pdef->addStartState(start);
    pdef->setGoal(MakeGoal(si, impl_->context));
    pdef->setOptimizationObjective(MakeDurationObjective(si, impl_->config.stop_on_first_solution));
    ob::PlannerPtr planner = MakePlanner(si, impl_->config, impl_->context->NextSeed());
    planner->setProblemDefinition(pdef);
    planner->setup();

    const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(r.time_budget_s));
    const std::int64_t cap = r.max_iterations;
    const ob::PlannerTerminationCondition ptc([&] {
      ++iterations;
      return (cap > 0 && iterations > cap) || Clock::now() >= deadline;
    });
    const ob::PlannerStatus status = planner->solve(ptc);
    out.iterations = iterations;
    if (status == ob::PlannerStatus::EXACT_SOLUTION && pdef->hasExactSolution()) {
      std::string error;
      out.trajectory = ReplayPath(*pdef->getSolutionPath()->as<oc::PathControl>(), *impl_->context, &error);
      if (out.trajectory.empty()) return finish(PlanStatus::kError, error);
      return finish(PlanStatus::kSolved, "");
    }
    if (status == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
      return finish(PlanStatus::kApproximate,
                    "approximate solution only, " + std::to_string(pdef->getSolutionDifference()) +
                        " from the goal after " + std::to_string(iterations) + " iterations");
    }
    return finish(PlanStatus::kNoSolution, std::string("planner status ") + status.asString() + " after " +
                                               std::to_string(iterations) + " iterations");
  } catch (const std::exception& e) {
    out.iterations = iterations;
    return finish(PlanStatus::kError, std::string("planner exception: ") + e.what());
  }
}

std::vector<std::pair<Vec3, Vec3>> KinodynamicPlanner::PropagateWithOmpl(const Vec3& p, const Vec3& v,
                                                                         const Vec3& a, int steps) {
  PlanRequest r;
  r.p = p;
  r.v = v;
  r.max_steps = steps + 1;
  LoadQuery(r, *impl_->model, impl_->config, impl_->checker, impl_->context.get());
  const oc::SpaceInformationPtr si = MakeSpaceInformation(impl_->context, r.max_steps);
  ob::ScopedState<> start(si);
  SetState(start.get(), p, v, 0);
  oc::Control* control = si->allocControl();
  SetControl(control, a);
  std::vector<ob::State*> states;
  si->propagate(start.get(), control, steps, states, true);
  std::vector<std::pair<Vec3, Vec3>> out;
  for (ob::State* s : states) {
    out.emplace_back(PositionOf(s), VelocityOf(s));
    si->freeState(s);
  }
  si->freeControl(control);
  return out;
}

bool KinodynamicPlanner::OmplStateValid(const PlanRequest& request, const Vec3& p, const Vec3& v, int k) {
  LoadQuery(request, *impl_->model, impl_->config, impl_->checker, impl_->context.get());
  const oc::SpaceInformationPtr si = MakeSpaceInformation(impl_->context, request.max_steps);
  ob::ScopedState<> state(si);
  SetState(state.get(), p, v, k);
  return si->isValid(state.get());
}

}  // namespace vp::planners
