// `orca`: the 3-D linear program (feasible optimum, minimax fallback), the ORCA half-spaces,
// encounters in open space (head-on, crossing, eight UAVs swapping antipodal points), the paper
// scenario, and the option parser.

#include "planners/orca.h"

#include "base/config_reader.h"
#include "base/rng.h"
#include "core/metrics.h"
#include "core/runner.h"
#include "core/simulator.h"
#include "planners/controller_factory.h"
#include "tests/core/test_world.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace vp::planners {
namespace {

using core::Vec3;
using orca::Plane;

constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 UnitVector(core::Rng* rng) {
  for (;;) {
    const Vec3 v(rng->Normal(), rng->Normal(), rng->Normal());
    if (v.norm() > 1e-6) return v.normalized();
  }
}
// Uniform in the ball of radius r.
Vec3 InBall(core::Rng* rng, double r) { return UnitVector(rng) * (r * std::cbrt(rng->Uniform())); }

double MaxViolation(const std::vector<Plane>& planes, std::size_t from, const Vec3& v) {
  double worst = -kInf;
  for (std::size_t i = from; i < planes.size(); ++i) worst = std::max(worst, orca::Violation(planes[i], v));
  return worst;
}

// Whether the ball and the planes, the soft ones (from `num_hard` on) relaxed by t, meet.
bool FeasibleRelaxed(std::vector<Plane> planes, std::size_t num_hard, double radius, double t) {
  for (std::size_t i = num_hard; i < planes.size(); ++i) planes[i].point -= t * planes[i].normal;
  bool feasible = false;
  orca::SolveLinearProgram(planes, planes.size(), radius, Vec3::Zero(), &feasible);
  return feasible;
}

// The least largest violation of the soft planes in the ball with the hard ones kept, by
// bisection on the feasibility of the relaxed program (independent of the minimax code).
double LeastMaxViolation(const std::vector<Plane>& planes, std::size_t num_hard, double radius) {
  double lo = 0.0, hi = 1.0;
  while (!FeasibleRelaxed(planes, num_hard, radius, hi)) hi *= 2.0;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (FeasibleRelaxed(planes, num_hard, radius, mid) ? hi : lo) = mid;
  }
  return hi;
}

// (a) Random feasible programs: the solution lies in every half-space and the ball, and it is
// the point of that convex set nearest the preferred velocity (variational inequality against
// feasible points sampled around a known one).
TEST(OrcaLinearProgram, FeasibleSolutionSatisfiesEveryPlaneAndIsTheNearestPoint) {
  core::Rng rng(20240611);
  int checked = 0;
  for (int instance = 0; instance < 3000; ++instance) {
    const double radius = rng.Uniform(0.5, 3.0);
    const Vec3 inside = InBall(&rng, 0.9 * radius);  // a point every plane admits
    const int n = 1 + static_cast<int>(rng.Uniform() * 40);
    std::vector<Plane> planes(n);
    for (Plane& p : planes) {
      p.normal = UnitVector(&rng);
      p.point = inside - rng.Uniform(0.0, 0.5 * radius) * p.normal;
    }
    const Vec3 preferred = InBall(&rng, 2.0 * radius);
    const std::size_t num_hard = static_cast<std::size_t>(rng.Uniform() * n);
    bool feasible = false;
    const Vec3 v = orca::SolveLinearProgram(planes, num_hard, radius, preferred, &feasible);
    ASSERT_TRUE(feasible) << "instance " << instance;
    ASSERT_LE(MaxViolation(planes, 0, v), 1e-9) << "instance " << instance;
    ASSERT_LE(v.norm(), radius * (1.0 + 1e-12)) << "instance " << instance;
    // Nearest point: (preferred - v) . (y - v) <= 0 for every feasible y.
    for (int k = 0; k < 200; ++k) {
      const Vec3 y = k == 0 ? inside : Vec3(inside + InBall(&rng, radius));
      if (y.norm() > radius || MaxViolation(planes, 0, y) > 0.0) continue;
      ASSERT_LE((preferred - v).dot(y - v), 1e-8) << "instance " << instance;
      ASSERT_LE((preferred - v).norm(), (preferred - y).norm() + 1e-9);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(OrcaLinearProgram, NoPlanesGivesThePreferredVelocityClippedToTheBall) {
  EXPECT_TRUE(orca::SolveLinearProgram({}, 0, 1.0, Vec3(0.3, -0.2, 0.1)).isApprox(Vec3(0.3, -0.2, 0.1)));
  EXPECT_TRUE(orca::SolveLinearProgram({}, 0, 1.0, Vec3(0.0, 3.0, 4.0)).isApprox(Vec3(0.0, 0.6, 0.8)));
}

// (a) Random infeasible programs: the fallback's largest violation is the least one in the ball
// (all planes soft), to 1e-7 m/s.
TEST(OrcaLinearProgram, InfeasibleFallbackMinimisesTheLargestViolation) {
  core::Rng rng(7);
  int infeasible = 0;
  for (int instance = 0; instance < 1500; ++instance) {
    const double radius = rng.Uniform(0.5, 2.0);
    const int n = 2 + static_cast<int>(rng.Uniform() * 20);
    std::vector<Plane> planes(n);
    for (Plane& p : planes) {
      // Half-spaces far out in random directions: most sets of them have no common point.
      p.normal = UnitVector(&rng);
      p.point = p.normal * rng.Uniform(0.2 * radius, 1.5 * radius);
    }
    bool feasible = true;
    const Vec3 v = orca::SolveLinearProgram(planes, 0, radius, UnitVector(&rng), &feasible);
    if (feasible) continue;
    ++infeasible;
    ASSERT_LE(v.norm(), radius * (1.0 + 1e-9));
    const double best = LeastMaxViolation(planes, 0, radius);
    const double got = MaxViolation(planes, 0, v);
    ASSERT_LE(got, best + 1e-7) << "instance " << instance << ": " << got << " vs " << best;
    ASSERT_GE(got, best - 1e-7) << "instance " << instance;
  }
  EXPECT_GT(infeasible, 500);
}

// (a) With hard planes (structure, NCEs) that have a common point and soft ones (UAVs) that
// conflict with them: the hard ones hold, the soft ones' largest violation is the least possible.
TEST(OrcaLinearProgram, InfeasibleFallbackKeepsTheHardPlanes) {
  core::Rng rng(11);
  int infeasible = 0;
  for (int instance = 0; instance < 1500; ++instance) {
    const double radius = rng.Uniform(0.5, 2.0);
    const Vec3 inside = InBall(&rng, 0.8 * radius);
    const int num_hard = 1 + static_cast<int>(rng.Uniform() * 8);
    const int num_soft = 1 + static_cast<int>(rng.Uniform() * 12);
    std::vector<Plane> planes(num_hard + num_soft);
    for (int i = 0; i < num_hard + num_soft; ++i) {
      Plane& p = planes[i];
      p.normal = UnitVector(&rng);
      p.point = i < num_hard ? Vec3(inside - rng.Uniform(0.0, 0.3 * radius) * p.normal)
                             : Vec3(p.normal * rng.Uniform(0.2 * radius, 1.5 * radius));
    }
    bool feasible = true;
    const Vec3 v = orca::SolveLinearProgram(planes, num_hard, radius, UnitVector(&rng), &feasible);
    if (feasible) continue;
    ++infeasible;
    ASSERT_LE(v.norm(), radius * (1.0 + 1e-9));
    for (int i = 0; i < num_hard; ++i) ASSERT_LE(orca::Violation(planes[i], v), 1e-9) << instance;
    const double best = LeastMaxViolation(planes, num_hard, radius);
    const double got = MaxViolation(planes, num_hard, v);
    ASSERT_LE(got, best + 1e-7) << "instance " << instance << ": " << got << " vs " << best;
  }
  EXPECT_GT(infeasible, 300);
}

// Closest approach of two spheres in relative motion over [0, horizon].
double ClosestApproach(const Vec3& x, const Vec3& w, double horizon) {
  const double t = w.squaredNorm() > 0.0 ? std::clamp(x.dot(w) / w.squaredNorm(), 0.0, horizon) : 0.0;
  return (x - w * t).norm();
}

// The reciprocal guarantee: velocities each agent picks in its own half-space keep them apart for
// the horizon; a pair not on a collision course keeps its current velocities admissible.
TEST(OrcaHalfSpaces, ReciprocalPlanesKeepAgentsApartOverTheHorizon) {
  core::Rng rng(3);
  int on_course = 0;
  for (int instance = 0; instance < 100000; ++instance) {
    const double R = rng.Uniform(0.1, 0.6);
    const double tau = rng.Uniform(0.5, 4.0);
    const Vec3 x = UnitVector(&rng) * rng.Uniform(R * 1.01, 5.0);  // other - self
    const Vec3 va = InBall(&rng, 1.5), vb = InBall(&rng, 1.5);
    const Plane pa = orca::ReciprocalPlane(x, va, vb, R, tau, 0.5, 0.1);
    const Plane pb = orca::ReciprocalPlane(-x, vb, va, R, tau, 0.5, 0.1);
    EXPECT_NEAR(pa.normal.norm(), 1.0, 1e-12);
    EXPECT_TRUE(pa.normal.isApprox(-pb.normal, 1e-9));
    const bool colliding = ClosestApproach(x, va - vb, tau) < R;
    on_course += colliding;
    if (!colliding) {
      EXPECT_LE(orca::Violation(pa, va), 1e-9);
      EXPECT_LE(orca::Violation(pb, vb), 1e-9);
    }
    // Any admissible pair: project random velocities onto each half-space.
    for (int k = 0; k < 3; ++k) {
      Vec3 a = InBall(&rng, 2.0), b = InBall(&rng, 2.0);
      a += std::max(0.0, orca::Violation(pa, a)) * pa.normal;
      b += std::max(0.0, orca::Violation(pb, b)) * pb.normal;
      EXPECT_GE(ClosestApproach(x, a - b, tau), R * (1.0 - 1e-9)) << "instance " << instance;
    }
  }
  EXPECT_GT(on_course, 1000);
}

TEST(OrcaHalfSpaces, StaticPlaneLimitsTheApproachSpeedToGapOverHorizon) {
  const Plane p = orca::StaticPlane(Vec3::UnitZ(), 0.5, 0.25, 2.0);
  // Towards the obstacle (-z) at most (0.5 - 0.25) / 2 m/s; away or sideways freely.
  EXPECT_NEAR(orca::Violation(p, Vec3(0.0, 0.0, -0.125)), 0.0, 1e-15);
  EXPECT_GT(orca::Violation(p, Vec3(0.0, 0.0, -0.2)), 0.0);
  EXPECT_LT(orca::Violation(p, Vec3(1.0, 0.0, 0.0)), 0.0);
  // Inside the inflated obstacle: a minimum speed away.
  EXPECT_GT(orca::Violation(orca::StaticPlane(Vec3::UnitZ(), 0.1, 0.25, 1.0), Vec3::Zero()), 0.0);
}

// --- Flights in open space -----------------------------------------------------------------------

// The paper's UAVs (r = 0.1 m, delta = 0.1 m, v_max = a_max = 1) with no NCEs and a "vertiport"
// of eight small pads on the floor of one corner, far from where the tests fly.
core::Model OpenSpaceModel(int num_uavs) {
  core::ScenarioConfig c = core::LoadScenarioConfig("data/scenarios/paper.yaml");
  c.num_uavs = num_uavs;
  c.num_nces = 0;
  std::vector<geometry::Component> components;
  std::vector<geometry::LandingPad> pads;
  for (int k = 0; k < 8; ++k) {
    geometry::Cylinder cyl;
    cyl.center = Vec3(-4.7 + 0.25 * k, -4.7, 0.05);
    cyl.radius = 0.1;
    cyl.length = 0.1;
    components.push_back({"pad" + std::to_string(k), geometry::ComponentKind::kPad, geometry::Shape::Of(cyl)});
    pads.push_back({k, cyl.center + Vec3(0.0, 0.0, 0.5)});
  }
  geometry::EntryRegion region;
  region.center = Vec3(4.0, 4.0, 0.5);
  region.size_x = region.size_y = 1.0;
  region.grid_x = region.grid_y = 3;
  return core::Model(c, geometry::VertiportStructure(components, pads, region));
}

struct Flight {
  core::EpisodeState state;
  std::vector<std::vector<Vec3>> paths;  // per UAV, every step (held after its mission ends)
  double min_centre_distance = kInf;     // between any two UAVs while both flew
  int steps = 0;
};

Flight Fly(const core::Model& model, const std::vector<Vec3>& starts, const std::vector<Vec3>& goals,
           core::Controller* controller) {
  Flight f;
  core::ResetEpisode(model, 1, 0, &f.state);
  core::EpisodeState& s = f.state;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    s.uavs[i].p = s.uavs[i].mission.start = starts[i];
    s.uavs[i].v.setZero();
    s.uavs[i].mission.destination = goals[i];
  }
  f.paths.resize(starts.size());
  std::vector<Vec3> a(starts.size());
  core::StepResult r;
  controller->BeginEpisode(model, s);
  while (!s.done) {
    controller->Act(model, s, nullptr, &a);
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LE(a[i].norm(), model.config().a_max * (1 + 1e-12));
    core::Step(model, a, &s, &r);
    ++f.steps;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      f.paths[i].push_back(s.uavs[i].p);
      for (std::size_t j = 0; j < i; ++j) {
        if (r.was_active[i] && r.was_active[j]) {
          f.min_centre_distance = std::min(f.min_centre_distance, (s.uavs[i].p - s.uavs[j].p).norm());
        }
      }
    }
  }
  return f;
}

void ExpectAllArrived(const core::Model& model, const Flight& f) {
  for (std::size_t i = 0; i < f.state.uavs.size(); ++i) {
    EXPECT_EQ(f.state.uavs[i].status, core::UavStatus::kSuccess)
        << "UAV " << i << ": " << core::ToString(f.state.uavs[i].status) << " ("
        << core::ToString(f.state.uavs[i].collision) << ")";
  }
  EXPECT_GT(f.min_centre_distance, model.uav_uav_threshold());
}

TEST(OrcaFlight, TwoUavsHeadOnPassWithoutContactAndSymmetrically) {
  const core::Model model = OpenSpaceModel(2);
  OrcaController orca;
  const Vec3 c(0.0, 0.0, 3.0);
  const Flight f = Fly(model, {c + Vec3(-3, 0, 0), c + Vec3(3, 0, 0)}, {c + Vec3(3, 0, 0), c + Vec3(-3, 0, 0)}, &orca);
  ExpectAllArrived(model, f);
  EXPECT_EQ(f.state.uavs[0].end_step, f.state.uavs[1].end_step);
  // They turned (did not merely slow down and stop): both left the line of centres.
  double lateral = 0.0;
  for (std::size_t k = 0; k < f.paths[0].size(); ++k) {
    const Vec3 p0 = f.paths[0][k] - c, p1 = f.paths[1][k] - c;
    // Half a turn about the vertical through the midpoint maps one path onto the other.
    EXPECT_NEAR(p0.x(), -p1.x(), 1e-9) << "step " << k;
    EXPECT_NEAR(p0.y(), -p1.y(), 1e-9) << "step " << k;
    EXPECT_NEAR(p0.z(), p1.z(), 1e-9) << "step " << k;
    lateral = std::max(lateral, std::hypot(p0.y(), p0.z()));
  }
  EXPECT_GT(lateral, 0.5 * model.uav_uav_threshold());
  // Each arrives within a few seconds of the 6 m a lone UAV flies in about 8 s.
  EXPECT_LT(f.state.uavs[0].end_step * model.config().dt, 14.0);
}

TEST(OrcaFlight, TwoUavsCrossingPassWithoutContactAndSymmetrically) {
  const core::Model model = OpenSpaceModel(2);
  OrcaController orca;
  const Vec3 c(0.0, 0.0, 3.0);
  const Flight f = Fly(model, {c + Vec3(-3, 0, 0), c + Vec3(0, -3, 0)}, {c + Vec3(3, 0, 0), c + Vec3(0, 3, 0)}, &orca);
  ExpectAllArrived(model, f);
  EXPECT_NEAR(f.state.uavs[0].end_step, f.state.uavs[1].end_step, 1);
  // Half a turn about the horizontal diagonal through the crossing point, (x, y, z) ->
  // (y, x, -z), maps one path onto the other: one climbs as much as the other descends.
  double vertical = 0.0;
  const std::size_t both = std::min(f.paths[0].size(), f.paths[1].size());
  for (std::size_t k = 0; k < both; ++k) {
    if (k > static_cast<std::size_t>(std::min(f.state.uavs[0].end_step, f.state.uavs[1].end_step)) - 1) break;
    const Vec3 p0 = f.paths[0][k] - c, p1 = f.paths[1][k] - c;
    EXPECT_NEAR(p0.x(), p1.y(), 1e-6) << "step " << k;
    EXPECT_NEAR(p0.y(), p1.x(), 1e-6) << "step " << k;
    EXPECT_NEAR(p0.z(), -p1.z(), 1e-6) << "step " << k;
    vertical = std::max(vertical, std::abs(p0.z()));
  }
  EXPECT_GT(vertical, 0.05);
}

TEST(OrcaFlight, EightUavsSwapAntipodalPointsOnACircle) {
  const core::Model model = OpenSpaceModel(8);
  OrcaController orca;
  const Vec3 c(0.0, 0.0, 3.0);
  std::vector<Vec3> starts, goals;
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8.0;
    starts.push_back(c + 3.5 * Vec3(std::cos(a), std::sin(a), 0.0));
    goals.push_back(c - 3.5 * Vec3(std::cos(a), std::sin(a), 0.0));
  }
  const Flight f = Fly(model, starts, goals, &orca);
  ExpectAllArrived(model, f);
  EXPECT_LT(f.steps * model.config().dt, 40.0);
}

// --- The paper scenario -------------------------------------------------------------------------

// (`vertiport run --scenario data/scenarios/paper.yaml --controller orca --episodes 100 --seed 1`
// is the measurement; here a smaller check on other episodes.) Missions to the lower pads,
// which need the side approach under the upper layer, succeed as well as the others.
TEST(OrcaPaperScenario, MissionsSucceedWithoutCollisionsIncludingTheLowerPads) {
  const core::Model model = core::testing::PaperModel();
  core::RunOptions o;
  o.episodes = 30;
  o.seed = 8;
  OrcaController orca;
  const core::RunResult run = core::RunEpisodes(model, &orca, o);
  const core::RunSummary s = core::Summarise(run);
  EXPECT_GE(s.successes, 0.95 * s.uav_missions) << "successes " << s.successes << " of " << s.uav_missions
                                                << ", uav-uav " << s.uav_uav << ", structure "
                                                << s.uav_structure << ", nce " << s.uav_nce;
  EXPECT_LE(s.collisions, 0.01 * s.uav_missions);
  int lower = 0, lower_ok = 0;
  for (const core::MissionRecord& m : run.missions) {
    if (model.structure().pads()[m.pad].landing_point.z() > 1.0) continue;
    ++lower;
    lower_ok += m.outcome == core::UavStatus::kSuccess;
  }
  EXPECT_GT(lower, 50);
  EXPECT_GE(lower_ok, 0.95 * lower);
  EXPECT_GT(orca.stats().uav_steps, 0);
}

// Onboard under a lossy, late edge link: each UAV flies on what it last heard of the others.
TEST(OrcaPaperScenario, FliesOnWhatTheEdgeLinkDelivers) {
  const core::Model model = core::testing::EditedModel([](core::ScenarioConfig* c) {
    c->link.latency_ms = 100.0;
    c->link.jitter_ms = 20.0;
    c->link.loss = 0.1;
  });
  core::RunOptions o;
  o.episodes = 10;
  o.seed = 3;
  OrcaController orca;
  const core::RunResult run = core::RunEpisodes(model, &orca, o);
  const core::RunSummary s = core::Summarise(run);
  EXPECT_GE(s.successes, 0.85 * s.uav_missions) << "successes " << s.successes << " of " << s.uav_missions;
}

// --- Options ------------------------------------------------------------------------------------

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OrcaOptions, ParsesKeysAndEchoesEveryField) {
  const OrcaConfig d = ParseOrcaControllerName("orca");
  EXPECT_FALSE(d.neighbor_dist.has_value());
  EXPECT_EQ(d.time_horizon, OrcaConfig().time_horizon);
  const OrcaConfig c = ParseOrcaControllerName(
      "orca,time_horizon=3,time_horizon_obstacles=1.5,neighbor_dist=2,max_neighbors=4,margin=0,"
      "lower_pad_approach=false");
  EXPECT_EQ(c.time_horizon, 3.0);
  EXPECT_EQ(c.time_horizon_obstacles, 1.5);
  EXPECT_EQ(*c.neighbor_dist, 2.0);
  EXPECT_EQ(c.max_neighbors, 4);
  EXPECT_EQ(c.margin, 0.0);
  EXPECT_FALSE(c.lower_pad_approach);
  const nlohmann::json j = OrcaParamsJson(c);
  EXPECT_EQ(j["neighbor_dist"], 2.0);
  EXPECT_EQ(j["time_horizon"], 3.0);
  EXPECT_EQ(OrcaParamsJson(d)["neighbor_dist"], "scenario");
  EXPECT_FALSE(ParseOrcaControllerName("orca,neighbor_dist=scenario").neighbor_dist.has_value());
}

TEST(OrcaOptions, BadInputNamesTheFieldAndTheValue) {
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,bogus=1"); }).rfind("--controller: orca: bogus: unknown orca option (known: neighbor_dist, ", 0), 0u)
      << ErrorOf([] { ParseOrcaControllerName("orca,bogus=1"); });
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,time_horizon=nan"); }),
            "--controller: orca: time_horizon: value nan must be a finite number > 0");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,time_horizon=inf"); }),
            "--controller: orca: time_horizon: value inf must be a finite number > 0");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,time_horizon_obstacles=0"); }),
            "--controller: orca: time_horizon_obstacles: value 0 must be a finite number > 0");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,time_horizon=-1"); }),
            "--controller: orca: time_horizon: value -1 must be a finite number > 0");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,time_horizon=abc"); }),
            "--controller: orca: time_horizon: value 'abc' is not a number");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,neighbor_dist=-2"); }),
            "--controller: orca: neighbor_dist: value -2 must be a finite number > 0 or 'scenario'");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,margin=1,margin=2"); }),
            "--controller: orca: margin: option given twice");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,margin"); }),
            "--controller: orca: option 'margin' is not key=value");
  EXPECT_EQ(ErrorOf([] { ParseOrcaControllerName("orca,"); }), "--controller: orca: empty option after ','");
  EXPECT_NE(ErrorOf([] { ParseOrcaControllerName("orca,max_neighbors=1.5"); }).find("max_neighbors: value '1.5'"),
            std::string::npos);
}

TEST(OrcaOptions, TheRegistryMakesOrcaWithAndWithoutOptions) {
  const core::Model model = core::testing::PaperModel();
  auto plain = MakeClassicalController("orca", model);
  ASSERT_NE(plain, nullptr);
  EXPECT_EQ(plain->name(), "orca");
  EXPECT_EQ(plain->placement(), core::Placement::kOnboard);
  EXPECT_EQ(plain->SensingRange(model), model.config().sensing_range);
  auto tuned = MakeClassicalController("orca,neighbor_dist=2.5", model);
  ASSERT_NE(tuned, nullptr);
  EXPECT_EQ(tuned->SensingRange(model), 2.5);
  EXPECT_EQ(MakeClassicalController("orcas", model), nullptr);
  EXPECT_EQ(MakeClassicalController("orca:x", model), nullptr);
  nlohmann::json stats;
  plain->WriteStats(&stats);
  EXPECT_EQ(stats["orca_params"]["time_horizon"], OrcaConfig().time_horizon);
}

}  // namespace
}  // namespace vp::planners

namespace vp::planners {
namespace {

// Why `sidestep_speed` exists: without it the perfectly symmetric crossing only slows down (the
// nearest boundary point of the velocity obstacle is the cut-off sphere's: pure deceleration).
TEST(OrcaFlight, PureOrcaDeadlocksTheSymmetricCrossing) {
  const core::Model model = OpenSpaceModel(2);
  OrcaConfig config;
  config.sidestep_speed = 0.0;
  OrcaController orca(config);
  const Vec3 c(0.0, 0.0, 3.0);
  const Flight f = Fly(model, {c + Vec3(-3, 0, 0), c + Vec3(0, -3, 0)}, {c + Vec3(3, 0, 0), c + Vec3(0, 3, 0)}, &orca);
  for (const core::UavState& u : f.state.uavs) EXPECT_EQ(u.status, core::UavStatus::kTimeout);
  EXPECT_GT(f.min_centre_distance, model.uav_uav_threshold());
}

}  // namespace
}  // namespace vp::planners
