// The safety layer around a controller: unchanged safe commands, constraint satisfaction on
// random states, fallbacks, every mapped Ipopt outcome, statistics, one solver per thread.

#include "safety/safety_layer.h"

#include "base/config_reader.h"
#include "base/rng.h"
#include "planners/reactive.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <thread>

namespace vp::safety {
namespace {

using core::Vec3;

// A controller that commands a fixed acceleration for every UAV.
class FixedController : public core::Controller {
 public:
  explicit FixedController(Vec3 a) : a_(a) {}
  std::string name() const override { return "fixed"; }
  void Act(const core::Model&, const core::EpisodeState& state, const core::Observation*,
           std::vector<Vec3>* actions) override {
    for (Vec3& a : *actions) a = a_;
  }
  void WriteStats(nlohmann::json* stats) const override { (*stats)["inner"] = 1; }

 private:
  Vec3 a_;
};

// The braking layer (these tests were written for it), with a wall-clock budget no loaded test
// machine hits: a budget that fires makes the outcome depend on timing (the time-limit test
// sets its own).
SafetyConfig TestConfig() {
  SafetyConfig config;
  config.problem.braking_decel = 0.5;
  config.ipopt.time_budget_ms = 1e4;
  return config;
}

SafetyLayer MakeLayer(SafetyConfig config = TestConfig()) {
  return SafetyLayer(std::make_unique<FixedController>(Vec3::Zero()), std::move(config));
}

Vec3 RandomInBall(core::Rng* rng, double radius) {
  for (;;) {
    const Vec3 v(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
    if (v.norm() <= 1.0) return radius * v;
  }
}

class SafetyLayerTest : public ::testing::Test {
 protected:
  const core::Model model_ = core::testing::PaperModel();
};

TEST_F(SafetyLayerTest, SafeNominalComesBackUnchangedWithoutSolverCall) {
  const core::EpisodeState s = core::testing::QuietState(model_);
  SafetyLayer layer = MakeLayer();
  const Vec3 a(0.3, -0.2, 0.4);
  const ProjectionOutcome out = layer.Project(model_, s, 0, a);
  EXPECT_EQ(out.path, ProjectionPath::kNominalSafe);
  EXPECT_EQ(out.action, a);  // bit for bit
  EXPECT_FALSE(out.fallback);
  EXPECT_EQ(layer.stats().solver_calls(), 0);
  EXPECT_EQ(layer.stats().modified, 0);
}

TEST_F(SafetyLayerTest, WrapsAnyControllerAndProjectsEveryActiveUav) {
  core::EpisodeState s = core::testing::QuietState(model_);
  s.uavs[2].status = core::UavStatus::kSuccess;
  SafetyLayer layer(std::make_unique<FixedController>(Vec3(2.0, 0, 0)), TestConfig());
  EXPECT_EQ(layer.name(), "fixed");
  std::vector<Vec3> actions(s.uavs.size(), Vec3::Zero());
  layer.BeginEpisode(model_, s);
  layer.Act(model_, s, nullptr, &actions);
  for (std::size_t i = 0; i < s.uavs.size(); ++i) {
    if (i == 2) {
      EXPECT_EQ(actions[i], Vec3(2.0, 0, 0));  // inactive: left alone
    } else {
      EXPECT_NEAR(actions[i].norm(), model_.config().a_max, 1e-5);  // clipped to the limit
      EXPECT_GT(actions[i].x(), 0.99);
    }
  }
  EXPECT_EQ(layer.stats().uav_steps, static_cast<std::int64_t>(s.uavs.size()) - 1);
}

// Random UAV states close to the structure, other UAVs and NCEs. Whenever sampling finds a safe
// command, the layer must return one (no fallback) that satisfies every constraint, and a
// certified one must be at least as close to the command as every safe sample.
void CheckRandomStates(const core::Model& model, SafetyConfig config, int* certified,
                       int* ipopt) {
  core::Rng rng(2024);
  SafetyLayer layer(std::make_unique<FixedController>(Vec3::Zero()), config);
  const auto& components = model.structure().components();
  int with_safe_action = 0;
  for (int trial = 0; trial < 600; ++trial) {
    core::EpisodeState s;
    core::ResetEpisode(model, 3, trial, &s);
    core::UavState& u = s.uavs[0];
    // Near a random component, another UAV or an NCE, moving with a random velocity.
    const int kind = trial % 3;
    Vec3 anchor;
    if (kind == 0) {
      const geometry::Cylinder& c = components[rng.Below(components.size())].shape.cylinder;
      anchor = c.center + c.axis * rng.Uniform(-1, 1) * c.half_length();
      const Vec3 off = RandomInBall(&rng, 1.0).normalized();
      u.p = geometry::PointCylinderDistance(anchor + off, c).nearest_point +
            off * rng.Uniform(0.22, 0.6);
    } else if (kind == 1) {
      s.uavs[1].p = Vec3(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(2.5, 4));
      s.uavs[1].v = RandomInBall(&rng, 1.0);
      u.p = s.uavs[1].p + RandomInBall(&rng, 1.0).normalized() * rng.Uniform(0.32, 0.8);
    } else {
      s.nces[0].p = Vec3(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(2.5, 4));
      s.nces[0].v = RandomInBall(&rng, 0.1);
      u.p = s.nces[0].p + RandomInBall(&rng, 1.0).normalized() * rng.Uniform(0.47, 0.9);
    }
    u.v = RandomInBall(&rng, 1.0);
    const Vec3 nominal = RandomInBall(&rng, 1.0);

    ProjectionProblem problem;
    BuildProblem(model, s, 0, nominal, config.problem, &problem);
    double best_sample = INFINITY;
    for (int k = 0; k < 4000; ++k) {
      const Vec3 x = RandomInBall(&rng, model.config().a_max);
      if (MinConstraint(problem, x) >= 0.0 && ActionIsSafe(model, s, 0, x)) {
        best_sample = std::min(best_sample, (x - nominal).squaredNorm());
      }
    }
    const ProjectionOutcome out = layer.Project(model, s, 0, nominal);
    if (!std::isfinite(best_sample)) continue;
    ++with_safe_action;
    ASSERT_FALSE(out.fallback) << "trial " << trial << " path " << ToString(out.path);
    EXPECT_TRUE(ActionIsSafe(model, s, 0, out.action)) << "trial " << trial;
    EXPECT_GE(MinConstraint(problem, out.action), -1e-6) << "trial " << trial;
    if (out.path == ProjectionPath::kAnalytic) {
      ++*certified;
      EXPECT_LE((out.action - nominal).squaredNorm(), best_sample + 1e-9) << "trial " << trial;
    }
    *ipopt += out.path == ProjectionPath::kIpopt;
  }
  EXPECT_GT(with_safe_action, 100);
}

TEST_F(SafetyLayerTest, RandomStatesWithASafeActionGetOneThatSatisfiesEveryConstraint) {
  int certified = 0, ipopt = 0;
  CheckRandomStates(model_, TestConfig(), &certified, &ipopt);
  EXPECT_GT(certified, 50);
}

TEST_F(SafetyLayerTest, IpoptAloneAlsoSatisfiesEveryConstraintOnRandomStates) {
  SafetyConfig config = TestConfig();
  config.analytic_projection = false;
  int certified = 0, ipopt = 0;
  CheckRandomStates(model_, config, &certified, &ipopt);
  EXPECT_EQ(certified, 0);
  EXPECT_GT(ipopt, 50);
}

TEST_F(SafetyLayerTest, ThePapersConstraintAloneAlsoHolds) {
  SafetyConfig config = TestConfig();
  config.problem.braking_decel = 0.0;
  int certified = 0, ipopt = 0;
  CheckRandomStates(model_, config, &certified, &ipopt);
}

// UAV 0 flying at v_max into the spine from 5 cm: no command can keep it clear.
core::EpisodeState HeadingIntoTheSpine(const core::Model& model) {
  core::EpisodeState s = core::testing::QuietState(model);
  s.uavs[0].p = Vec3(0.1 + model.structure_threshold() + 0.05, 0.0, 1.0);
  s.uavs[0].v = Vec3(-1.0, 0.0, 0.0);
  return s;
}

TEST_F(SafetyLayerTest, InfeasibleTakesTheNominalFallbackAndIsCounted) {
  const core::EpisodeState s = HeadingIntoTheSpine(model_);
  SafetyLayer layer = MakeLayer();
  const Vec3 a(-0.5, 0.0, 0.0);
  const ProjectionOutcome out = layer.Project(model_, s, 0, a);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.path, ProjectionPath::kCertifiedInfeasible);
  EXPECT_EQ(out.action, a);
  EXPECT_EQ(layer.stats().fallbacks, 1);
  EXPECT_EQ(layer.stats().infeasible, 1);
  EXPECT_EQ(layer.stats().solver_calls(), 0);
}

TEST_F(SafetyLayerTest, InfeasibleTakesTheBrakeFallback) {
  const core::EpisodeState s = HeadingIntoTheSpine(model_);
  SafetyConfig config = TestConfig();
  config.fallback = FallbackMode::kBrake;
  SafetyLayer layer = MakeLayer(config);
  const ProjectionOutcome out = layer.Project(model_, s, 0, Vec3(-0.5, 0.0, 0.0));
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.action, Vec3(model_.config().a_max, 0.0, 0.0));  // against v, within a_max
  EXPECT_EQ(layer.stats().fallbacks, 1);
  EXPECT_EQ(layer.stats().modified, 1);
  // At (almost) rest the brake stops exactly: a = -v / dt.
  core::EpisodeState slow = s;
  slow.uavs[0].v = Vec3(0.0, 0.0, -0.05);
  slow.uavs[0].p.x() = 0.1 + model_.structure_threshold() - 0.001;  // already too close
  const ProjectionOutcome stop = layer.Project(model_, slow, 0, Vec3::Zero());
  EXPECT_TRUE(stop.fallback);
  EXPECT_TRUE(stop.action.isApprox(Vec3(0.0, 0.0, 0.5)));
}

// Two UAVs predicted on either side, 3 mm inside the threshold: each constraint alone can be
// met (no certificate of infeasibility), both together cannot, so Ipopt is called. Used with
// margin 0: the 3 mm must be within the step's 5 mm of reach of the solver's threshold.
core::EpisodeState Squeezed(const core::Model& model) {
  core::EpisodeState s = core::testing::QuietState(model);
  const double gap = model.uav_uav_threshold() - 0.003;
  s.uavs[1].p = s.uavs[0].p + Vec3(gap, 0, 0);
  s.uavs[2].p = s.uavs[0].p - Vec3(gap, 0, 0);
  return s;
}

// A state whose command must be projected (brake for UAV 1 ahead) and can be.
core::EpisodeState NeedsProjection(const core::Model& model) {
  core::EpisodeState s = core::testing::QuietState(model);
  s.uavs[1].p = s.uavs[0].p + Vec3(0.75, 0.0, 0.0);
  s.uavs[0].v = Vec3(0.6, 0.0, 0.0);
  return s;
}

ProjectionOutcome ProjectWithIpopt(const core::Model& model, const core::EpisodeState& s,
                                   SafetyConfig config) {
  config.analytic_projection = false;
  SafetyLayer layer = MakeLayer(config);
  return layer.Project(model, s, 0, Vec3(0.5, 0.0, 0.0));
}

TEST_F(SafetyLayerTest, IpoptSolved) {
  const ProjectionOutcome out = ProjectWithIpopt(model_, NeedsProjection(model_), TestConfig());
  EXPECT_EQ(out.path, ProjectionPath::kIpopt);
  ASSERT_TRUE(out.has_solver_outcome);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kSolved);
  EXPECT_FALSE(out.fallback);
  EXPECT_LT(out.action.x(), 0.5);  // less acceleration towards UAV 1 than commanded
  EXPECT_TRUE(ActionIsSafe(model_, NeedsProjection(model_), 0, out.action));
}

TEST_F(SafetyLayerTest, IpoptAcceptable) {
  SafetyConfig config = TestConfig();
  config.ipopt.extra = {{"tol", "1e-30"}, {"acceptable_tol", "1e3"}, {"acceptable_iter", "1"}};
  const ProjectionOutcome out = ProjectWithIpopt(model_, NeedsProjection(model_), config);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kAcceptable);
  EXPECT_FALSE(out.fallback);  // a feasible point: re-checked and used
}

TEST_F(SafetyLayerTest, IpoptInfeasibleTakesTheFallback) {
  SafetyConfig config = TestConfig();
  config.analytic_projection = false;
  config.problem.margin = 0.0;
  config.ipopt.extra = {{"expect_infeasible_problem", "yes"}};
  config.ipopt.max_iterations = 100;  // ~15 restoration iterations to the verdict
  SafetyLayer layer = MakeLayer(config);
  const Vec3 a(0.5, 0.0, 0.0);
  const ProjectionOutcome out = layer.Project(model_, Squeezed(model_), 0, a);
  EXPECT_EQ(out.path, ProjectionPath::kIpopt);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kInfeasible);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.action, a);
  EXPECT_EQ(layer.stats().infeasible, 1);
  EXPECT_EQ(layer.stats().fallbacks, 1);
}

TEST_F(SafetyLayerTest, JointlyInfeasiblePairIsCertifiedWithoutSolverCall) {
  SafetyConfig config = TestConfig();
  config.problem.margin = 0.0;
  SafetyLayer layer = MakeLayer(config);
  const ProjectionOutcome out = layer.Project(model_, Squeezed(model_), 0, Vec3(0.5, 0.0, 0.0));
  EXPECT_EQ(out.path, ProjectionPath::kCertifiedInfeasible);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(layer.stats().solver_calls(), 0);
  EXPECT_EQ(layer.stats().infeasible, 1);
}

TEST_F(SafetyLayerTest, IpoptIterationLimit) {
  SafetyConfig config = TestConfig();
  config.ipopt.max_iterations = 1;
  const ProjectionOutcome out = ProjectWithIpopt(model_, NeedsProjection(model_), config);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kIterationLimit);
}

TEST_F(SafetyLayerTest, IpoptTimeLimitFromTheWallClockBudget) {
  SafetyConfig config = TestConfig();
  config.ipopt.time_budget_ms = 1e-9;
  const ProjectionOutcome out = ProjectWithIpopt(model_, NeedsProjection(model_), config);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kTimeLimit);
}

TEST_F(SafetyLayerTest, IpoptInvalidNumberFromABrokenNeighbourState) {
  core::EpisodeState s = NeedsProjection(model_);
  s.uavs[1].v = Vec3(NAN, 0.0, 0.0);
  SafetyLayer layer = MakeLayer();
  const Vec3 a(0.5, 0.0, 0.0);
  const ProjectionOutcome out = layer.Project(model_, s, 0, a);
  EXPECT_EQ(out.path, ProjectionPath::kIpopt);  // NaN is never certified
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kInvalidNumber);
  EXPECT_TRUE(out.fallback);
  EXPECT_EQ(out.action, a);
}

TEST_F(SafetyLayerTest, IpoptInternalErrorFromAnUnavailableLinearSolver) {
  SafetyConfig config = TestConfig();
  config.ipopt.extra = {{"linear_solver", "ma27"}};  // HSL is not part of Debian's Ipopt
  const ProjectionOutcome out = ProjectWithIpopt(model_, NeedsProjection(model_), config);
  EXPECT_EQ(out.solver_outcome, SolverOutcome::kInternalError);
  EXPECT_TRUE(out.fallback);
  // The broken application is dropped: the next solve with good options works.
  EXPECT_EQ(ProjectWithIpopt(model_, NeedsProjection(model_), TestConfig()).solver_outcome,
            SolverOutcome::kSolved);
}

// Restoration_Failed is the one mapped outcome no test provokes: on this problem family Ipopt
// 3.11.9 ends every failed restoration in Infeasible_Problem_Detected or an iteration limit
// (tried: start_with_resto, resto.max_iter, resto_failure_feasibility_threshold, zero
// gradients, points inside a cylinder). The mapping itself is checked here.
TEST(MapIpoptStatus, EveryStatusHasAnOutcome) {
  // Ipopt's ApplicationReturnStatus values (IpReturnCodes_inc.h; Ipopt headers stay private).
  using O = SolverOutcome;
  EXPECT_EQ(MapIpoptStatus(0), O::kSolved);              // Solve_Succeeded
  EXPECT_EQ(MapIpoptStatus(1), O::kAcceptable);          // Solved_To_Acceptable_Level
  EXPECT_EQ(MapIpoptStatus(3), O::kAcceptable);          // Search_Direction_Becomes_Too_Small
  EXPECT_EQ(MapIpoptStatus(6), O::kAcceptable);          // Feasible_Point_Found
  EXPECT_EQ(MapIpoptStatus(2), O::kInfeasible);          // Infeasible_Problem_Detected
  EXPECT_EQ(MapIpoptStatus(-2), O::kRestorationFailed);  // Restoration_Failed
  EXPECT_EQ(MapIpoptStatus(-1), O::kIterationLimit);     // Maximum_Iterations_Exceeded
  EXPECT_EQ(MapIpoptStatus(-4), O::kTimeLimit);          // Maximum_CpuTime_Exceeded
  EXPECT_EQ(MapIpoptStatus(5, true), O::kTimeLimit);     // User_Requested_Stop
  EXPECT_EQ(MapIpoptStatus(5, false), O::kInternalError);
  EXPECT_EQ(MapIpoptStatus(-13), O::kInvalidNumber);     // Invalid_Number_Detected
  // Diverging_Iterates, Error_In_Step_Computation, Not_Enough_Degrees_Of_Freedom,
  // Invalid_Problem_Definition, Invalid_Option, Unrecoverable_Exception,
  // NonIpopt_Exception_Thrown, Insufficient_Memory, Internal_Error.
  for (int s : {4, -3, -10, -11, -12, -100, -101, -102, -199}) {
    EXPECT_EQ(MapIpoptStatus(s), O::kInternalError) << s;
  }
}

TEST_F(SafetyLayerTest, StatsHaveTheSummaryKeys) {
  SafetyLayer layer(std::make_unique<FixedController>(Vec3::Zero()), TestConfig());
  layer.Project(model_, core::testing::QuietState(model_), 0, Vec3::Zero());
  layer.Project(model_, HeadingIntoTheSpine(model_), 0, Vec3::Zero());
  nlohmann::json stats = nlohmann::json::object();
  layer.WriteStats(&stats);
  EXPECT_EQ(stats["inner"], 1);  // the inner controller's own figures stay
  const nlohmann::json& j = stats["safety_stats"];
  for (const char* key : {"uav_steps", "solver_calls", "projected_fraction", "infeasible",
                          "fallbacks", "solver_status", "latency_ms", "paths", "params"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"p50", "p99", "max"}) EXPECT_TRUE(j["latency_ms"].contains(key));
  for (int i = 0; i < kNumSolverOutcomes; ++i) {
    EXPECT_TRUE(j["solver_status"].contains(ToString(SolverOutcome(i))));
  }
  EXPECT_EQ(j["uav_steps"], 2);
  EXPECT_DOUBLE_EQ(j["projected_fraction"].get<double>(), 0.5);
  EXPECT_EQ(j["params"]["fallback"], "nominal");
  EXPECT_EQ(j["params"]["braking_decel"], 0.5);
  EXPECT_EQ(j["params"]["sensing_range"], "controller");
}

// MUMPS is not thread-safe: each thread must get its own Ipopt objects, and results must not
// depend on what other threads solve at the same time.
TEST_F(SafetyLayerTest, ThreadsSolveIndependently) {
  SafetyConfig config = TestConfig();
  config.analytic_projection = false;
  std::vector<core::EpisodeState> states;
  std::vector<Vec3> nominal;
  core::Rng rng(9);
  for (int k = 0; k < 40; ++k) {
    core::EpisodeState s = NeedsProjection(model_);
    s.uavs[0].v = Vec3(rng.Uniform(0.3, 0.9), rng.Uniform(-0.2, 0.2), 0.0);
    states.push_back(s);
    nominal.push_back(Vec3(rng.Uniform(0, 1), rng.Uniform(-0.3, 0.3), 0.0));
  }
  auto solve_all = [&](std::vector<Vec3>* out) {
    SafetyLayer layer = MakeLayer(config);
    for (std::size_t k = 0; k < states.size(); ++k) {
      out->push_back(layer.Project(model_, states[k], 0, nominal[k]).action);
    }
  };
  std::vector<Vec3> alone, first, second;
  solve_all(&alone);
  std::thread t1(solve_all, &first), t2(solve_all, &second);
  t1.join();
  t2.join();
  ASSERT_EQ(first.size(), alone.size());
  for (std::size_t k = 0; k < alone.size(); ++k) {
    EXPECT_LT((first[k] - alone[k]).norm(), 1e-9) << k;
    EXPECT_LT((second[k] - alone[k]).norm(), 1e-9) << k;
  }
}

// Two UAVs closing head-on at 2 m/s, 1 m apart (0.8 m of surface distance): the braking layer
// must act on UAV 0 if it knows UAV 1, and leave it alone if UAV 1 is beyond its sensing range.
TEST_F(SafetyLayerTest, ThreatsBeyondTheSensingRangeAreNotSeen) {
  core::EpisodeState s = core::testing::QuietState(model_);
  s.uavs[0].p = Vec3(0.0, 3.0, 3.0);
  s.uavs[0].v = Vec3(1.0, 0.0, 0.0);
  s.uavs[1].p = Vec3(1.0, 3.0, 3.0);
  s.uavs[1].v = Vec3(-1.0, 0.0, 0.0);
  const Vec3 a(-0.2, 0.0, 0.0);  // within both limits: only UAV 1 can make it unsafe
  auto project = [&](double range) {
    SafetyConfig config = TestConfig();
    config.sensing_range = range;
    SafetyLayer layer = MakeLayer(config);
    return layer.Project(model_, s, 0, a);
  };
  const ProjectionOutcome blind = project(0.7);
  EXPECT_EQ(blind.path, ProjectionPath::kNominalSafe);
  EXPECT_EQ(blind.action, a);
  for (double range : {0.9, 3.0, std::numeric_limits<double>::infinity()}) {
    EXPECT_NE(project(range).path, ProjectionPath::kNominalSafe) << range;
  }
  // Without an explicit range the layer takes the wrapped controller's (the scenario's 3 m).
  SafetyLayer inherited = MakeLayer();
  EXPECT_EQ(inherited.LayerSensingRange(model_), model_.config().sensing_range);
  EXPECT_NE(inherited.Project(model_, s, 0, a).path, ProjectionPath::kNominalSafe);
}

// Where every barrier is positive now (h(x) > 0), the CBF condition h(x+) >= (1 - gamma) h(x)
// is stricter than the projection's h(x+) >= 0: a command the CBF mode accepts unchanged the
// projection accepts too, and the CBF mode acts on some the projection lets pass.
TEST_F(SafetyLayerTest, CbfIsStricterThanTheProjectionAwayFromContact) {
  core::Rng rng(21);
  int stricter = 0;
  for (int trial = 0; trial < 300; ++trial) {
    core::EpisodeState s = core::testing::QuietState(model_);
    // Far from the structure and the parked UAVs; UAV 1 outside the threshold of UAV 0.
    s.uavs[0].p = Vec3(rng.Uniform(2.5, 3.5), rng.Uniform(-1.0, 1.0), rng.Uniform(2.0, 3.0));
    s.uavs[0].v = RandomInBall(&rng, 1.0);
    const Vec3 direction = RandomInBall(&rng, 1.0).normalized();
    s.uavs[1].p = s.uavs[0].p + rng.Uniform(0.35, 1.0) * direction;
    s.uavs[1].v = RandomInBall(&rng, 1.0);
    const Vec3 a = RandomInBall(&rng, 1.0);
    SafetyConfig projection = TestConfig();
    projection.problem.braking_decel = 0.0;
    SafetyConfig cbf = projection;
    cbf.mode = SafetyMode::kCbf;
    cbf.problem.cbf_gamma = 0.3;
    SafetyLayer p_layer = MakeLayer(projection), c_layer = MakeLayer(cbf);
    const ProjectionOutcome p = p_layer.Project(model_, s, 0, a);
    const ProjectionOutcome c = c_layer.Project(model_, s, 0, a);
    if (c.path == ProjectionPath::kNominalSafe) {
      EXPECT_EQ(p.path, ProjectionPath::kNominalSafe) << "trial " << trial;
    }
    stricter += p.path == ProjectionPath::kNominalSafe && c.path != ProjectionPath::kNominalSafe;
  }
  EXPECT_GT(stricter, 10);
}

TEST(SafetyConfig, BadValuesAreRejectedWithTheValue) {
  SafetyConfig c;
  c.ipopt.time_budget_ms = 0.0;
  try {
    c.Validate();
    FAIL() << "no throw";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("time_budget_ms: value 0"), std::string::npos)
        << e.what();
  }
  c = SafetyConfig{};
  c.ipopt.mu_strategy = "fast";
  EXPECT_THROW(c.Validate(), io::ConfigError);
}

}  // namespace
}  // namespace vp::safety
