#include "core/simulator.h"

#include "test_world.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vp::core {
namespace {

using testing::EditedModel;
using testing::PaperModel;
using testing::QuietState;

// A dense reward term (limit, step, progress) as the scenario counts it per step.
double Dense(const ScenarioConfig& c, double per_step) {
  return c.reward.unit == RewardUnit::kPerSecond ? per_step * c.dt : per_step;
}

Model StillNceModel() {
  return EditedModel([](ScenarioConfig* c) { c->nce_speed = 0.0; });
}

TEST(KinematicsTest, ConstantAccelerationMatchesAnalyticSolution) {
  const Model model = EditedModel([](ScenarioConfig* c) { c->v_max = 100.0; });
  const Vec3 a(0.3, -0.4, 0.5);  // |a| < a_max
  Vec3 p(1.0, 2.0, 3.0), v(0.1, 0.0, -0.2);
  const Vec3 p0 = p, v0 = v;
  for (int k = 1; k <= 40; ++k) {
    const KinematicStep s = IntegrateUav(model.config(), p, v, a);
    p = s.p_next;
    v = s.v_next;
    const double t = k * model.config().dt;
    // The trapezoidal position update is exact for constant acceleration.
    EXPECT_NEAR((p - (p0 + v0 * t + 0.5 * a * t * t)).norm(), 0.0, 1e-12) << "step " << k;
    EXPECT_NEAR((v - (v0 + a * t)).norm(), 0.0, 1e-12);
    EXPECT_FALSE(s.limit_exceeded);
  }
}

TEST(KinematicsTest, AccelerationIsClippedToAmaxAndFlagged) {
  const Model model = PaperModel();
  const KinematicStep s = IntegrateUav(model.config(), Vec3::Zero(), Vec3::Zero(), Vec3(3, 0, 4));
  EXPECT_NEAR(s.a_applied.norm(), model.config().a_max, 1e-12);
  EXPECT_NEAR(s.a_applied.x() / s.a_applied.z(), 0.75, 1e-12);  // direction kept
  EXPECT_TRUE(s.limit_exceeded);
}

TEST(KinematicsTest, AccelerationExactlyAtAmaxIsNotPenalised) {
  const Model model = PaperModel();
  const Vec3 a = Vec3(1, 1, 1).normalized() * model.config().a_max;
  EXPECT_FALSE(IntegrateUav(model.config(), Vec3::Zero(), Vec3::Zero(), a).limit_exceeded);
}

TEST(KinematicsTest, SpeedIsClippedToVmaxAndAppliedAccelerationIsConsistent) {
  const Model model = PaperModel();
  const ScenarioConfig& c = model.config();
  const Vec3 v(0.0, 0.98, 0.0);
  const KinematicStep s = IntegrateUav(c, Vec3::Zero(), v, Vec3(0.0, 1.0, 0.0));
  EXPECT_NEAR(s.v_next.norm(), c.v_max, 1e-12);
  EXPECT_TRUE(s.limit_exceeded);
  EXPECT_LE(s.a_applied.norm(), c.a_max + 1e-12);
  // The recorded applied acceleration reproduces the step through the paper's kinematics.
  EXPECT_NEAR((s.v_next - (v + c.dt * s.a_applied)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.p_next - c.dt * 0.5 * (v + s.v_next)).norm(), 0.0, 1e-12);
}

TEST(StepTest, NonFiniteActionIsCountedAndTheUavHovers) {
  const Model model = StillNceModel();
  EpisodeState s = QuietState(model);
  s.uavs[0].v = Vec3(0.2, 0.0, 0.0);
  const Vec3 p0 = s.uavs[0].p;
  std::vector<Vec3> actions(s.uavs.size(), Vec3::Zero());
  actions[0] = Vec3(std::nan(""), 0.0, 0.0);
  actions[1] = Vec3(INFINITY, 0.0, 0.0);
  StepResult r;
  Step(model, actions, &s, &r);
  EXPECT_EQ(s.non_finite_actions, 2);
  EXPECT_EQ(r.applied[0], Vec3::Zero());
  EXPECT_NEAR((s.uavs[0].p - (p0 + Vec3(0.02, 0, 0))).norm(), 0.0, 1e-12);  // coasts at v
  EXPECT_TRUE(s.uavs[0].active());
}

// Places UAV 0 so that after one zero-acceleration step its centre gap to `target` is `gap`.
struct MarginCase {
  double offset;  // centre gap minus threshold
  bool collides;
};
void PrintTo(const MarginCase& c, std::ostream* os) { *os << "offset " << c.offset; }

class UavUavMarginTest : public ::testing::TestWithParam<MarginCase> {};

TEST_P(UavUavMarginTest, CollisionExactlyAtTheMargin) {
  const Model model = StillNceModel();
  EpisodeState s = QuietState(model);
  const double thr = model.uav_uav_threshold();
  s.uavs[1].p = s.uavs[0].p + Vec3(thr + GetParam().offset, 0.0, 0.0);
  StepResult r;
  Step(model, std::vector<Vec3>(s.uavs.size(), Vec3::Zero()), &s, &r);
  EXPECT_EQ(s.uavs[0].status == UavStatus::kCollided, GetParam().collides);
  EXPECT_EQ(s.uavs[1].status == UavStatus::kCollided, GetParam().collides);
  if (GetParam().collides) {
    EXPECT_EQ(s.uavs[0].collision, CollisionKind::kUav);
    EXPECT_EQ(s.uavs[0].partner, 1);
    EXPECT_EQ(s.uavs[1].partner, 0);
  }
}

std::string MarginName(const ::testing::TestParamInfo<MarginCase>& info) {
  static const char* const kNames[] = {"JustInside", "Exactly", "JustOutside", "Clear"};
  return kNames[info.index];
}

INSTANTIATE_TEST_SUITE_P(Margins, UavUavMarginTest,
                         ::testing::Values(MarginCase{-1e-9, true}, MarginCase{0.0, true},
                                           MarginCase{1e-9, false}, MarginCase{0.05, false}),
                         MarginName);

TEST(StepTest, UavNceCollisionAtTheMargin) {
  const Model model = StillNceModel();
  for (const MarginCase mc : {MarginCase{-1e-9, true}, MarginCase{1e-9, false}}) {
    EpisodeState s = QuietState(model);
    s.nces[2].p = s.uavs[3].p + Vec3(0.0, model.uav_nce_threshold() + mc.offset, 0.0);
    StepResult r;
    Step(model, std::vector<Vec3>(s.uavs.size(), Vec3::Zero()), &s, &r);
    EXPECT_EQ(s.uavs[3].status == UavStatus::kCollided, mc.collides) << mc.offset;
    if (mc.collides) {
      EXPECT_EQ(s.uavs[3].collision, CollisionKind::kNce);
      EXPECT_EQ(s.uavs[3].partner, 2);
      ASSERT_EQ(r.events.size(), 1u);
      EXPECT_EQ(r.events[0].type, EventType::kCollision);
      EXPECT_EQ(r.events[0].with_kind, CollisionKind::kNce);
    }
  }
}

TEST(StepTest, UavStructureCollisionAtTheMarginNamesTheComponent) {
  const Model model = StillNceModel();
  const int pad = model.structure().FindComponent("pad_upper_px");
  ASSERT_GE(pad, 0);
  // Above the pad's top cap (z = 1.5), off the frame's end: centre gap = z - 1.5.
  for (const MarginCase mc : {MarginCase{-1e-9, true}, MarginCase{1e-9, false}}) {
    EpisodeState s = QuietState(model);
    s.uavs[2].p = Vec3(1.1, 0.0, 1.5 + model.structure_threshold() + mc.offset);
    StepResult r;
    Step(model, std::vector<Vec3>(s.uavs.size(), Vec3::Zero()), &s, &r);
    EXPECT_EQ(s.uavs[2].status == UavStatus::kCollided, mc.collides) << mc.offset;
    if (mc.collides) {
      EXPECT_EQ(s.uavs[2].collision, CollisionKind::kStructure);
      EXPECT_EQ(s.uavs[2].partner, pad);
    }
  }
}

TEST(StepTest, CollidedUavLeavesTheEpisodeOthersContinue) {
  const Model model = StillNceModel();
  EpisodeState s = QuietState(model);
  s.uavs[1].p = s.uavs[0].p + Vec3(0.1, 0, 0);
  StepResult r;
  std::vector<Vec3> zero(s.uavs.size(), Vec3::Zero());
  Step(model, zero, &s, &r);
  EXPECT_EQ(s.num_active, static_cast<int>(s.uavs.size()) - 2);
  EXPECT_FALSE(s.done);
  const Vec3 frozen = s.uavs[0].p;
  Step(model, zero, &s, &r);
  EXPECT_EQ(s.uavs[0].p, frozen);
  EXPECT_EQ(r.rewards[0], 0.0);
}

// UAV 0 0.01 m inside the +x face, flying out at 0.5 m/s, away from its destination (no
// progress bonus).
EpisodeState AboutToLeaveThroughPlusX(const Model& model) {
  EpisodeState s = QuietState(model);
  s.uavs[0].p = Vec3(model.config().airspace_hi.x() - 0.01, 0.0, 3.0);
  s.uavs[0].v = Vec3(0.5, 0.0, 0.0);
  s.uavs[0].mission.destination = Vec3(0.0, 0.0, 3.0);
  return s;
}

TEST(StepTest, BoundaryViolationPenalisesEveryStepOutsideWithoutEndingTheMission) {
  const Model model = StillNceModel();
  const ScenarioConfig& c = model.config();
  EpisodeState s = AboutToLeaveThroughPlusX(model);
  StepResult r;
  std::vector<Vec3> zero(s.uavs.size(), Vec3::Zero());
  Step(model, zero, &s, &r);
  EXPECT_TRUE(s.uavs[0].active());
  EXPECT_EQ(s.uavs[0].boundary_exits, 1);
  EXPECT_DOUBLE_EQ(r.rewards[0], Dense(c, c.reward.step) + c.reward.boundary);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].type, EventType::kBoundary);
  Step(model, zero, &s, &r);  // still outside: penalised again, no second exit
  EXPECT_DOUBLE_EQ(r.rewards[0], Dense(c, c.reward.step) + c.reward.boundary);
  EXPECT_EQ(s.uavs[0].boundary_exits, 1);
  EXPECT_TRUE(r.events.empty());
}

TEST(StepTest, BoundaryPenaltyOnExitIsPaidOncePerExit) {
  const Model model = EditedModel([](ScenarioConfig* c) {
    c->nce_speed = 0.0;
    c->reward.boundary_per = BoundaryPenalty::kOnExit;
  });
  const ScenarioConfig& c = model.config();
  EpisodeState s = AboutToLeaveThroughPlusX(model);
  StepResult r;
  std::vector<Vec3> zero(s.uavs.size(), Vec3::Zero());
  Step(model, zero, &s, &r);  // leaves: penalised
  EXPECT_DOUBLE_EQ(r.rewards[0], Dense(c, c.reward.step) + c.reward.boundary);
  Step(model, zero, &s, &r);  // still outside: not again
  EXPECT_DOUBLE_EQ(r.rewards[0], Dense(c, c.reward.step));
  // Back in, then out again: a second exit, a second penalty.
  std::vector<Vec3> back(s.uavs.size(), Vec3::Zero());
  back[0] = Vec3(-c.a_max, 0.0, 0.0);
  while (s.uavs[0].outside) Step(model, back, &s, &r);
  back[0] = Vec3(c.a_max, 0.0, 0.0);
  while (!s.uavs[0].outside) Step(model, back, &s, &r);
  EXPECT_EQ(s.uavs[0].boundary_exits, 2);
  EXPECT_LE(r.rewards[0], c.reward.boundary + 1e-9);  // the dense terms are <= 0 moving away
}

TEST(MissionTest, StartRadiusPutsEveryStartNearItsDestinationAndClear) {
  const double radius = 0.8;
  const Model model = EditedModel([&](ScenarioConfig* c) { c->start_radius = radius; });
  const Model paper = PaperModel();
  const ScenarioConfig& c = model.config();
  int moved = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    EpisodeState s, p;
    ResetEpisode(model, seed, 3, &s);
    ResetEpisode(paper, seed, 3, &p);
    for (std::size_t i = 0; i < s.uavs.size(); ++i) {
      const UavState& u = s.uavs[i];
      // The same missions as the paper's episode, only the start moved.
      EXPECT_EQ(u.mission.destination, p.uavs[i].mission.destination);
      EXPECT_EQ(u.p, u.mission.start);
      const double d = (u.p - u.mission.destination).norm();
      if (u.p == p.uavs[i].p) continue;  // no clear point found: the paper's start
      ++moved;
      EXPECT_GE(d, c.eps_dis - 1e-12);
      EXPECT_LE(d, radius + 1e-12);
      EXPECT_GT(model.structure().PointDistance(u.p).signed_distance, model.structure_threshold());
      EXPECT_TRUE((u.p.array() >= c.airspace_lo.array()).all() && (u.p.array() <= c.airspace_hi.array()).all());
      for (std::size_t j = 0; j < i; ++j) EXPECT_GT((u.p - s.uavs[j].p).norm(), model.uav_uav_threshold());
    }
  }
  EXPECT_GT(moved, 1100);  // of 1200 UAVs: a clear point is nearly always found
}

TEST(StepTest, SuccessNeedsBothDistanceAndSpeed) {
  const Model model = StillNceModel();
  const ScenarioConfig& c = model.config();
  struct Case { double distance, speed; bool success; };
  for (const Case k : {Case{0.05, 0.1, true}, Case{0.15, 0.0, false}, Case{0.0, 0.25, false},
                       Case{0.09, 0.19, true}}) {
    EpisodeState s = QuietState(model);
    // After one step with the velocity held constant by a zero command.
    s.uavs[0].v = Vec3(k.speed, 0.0, 0.0);
    s.uavs[0].mission.destination = s.uavs[0].p + Vec3(c.dt * k.speed + k.distance, 0, 0);
    StepResult r;
    Step(model, std::vector<Vec3>(s.uavs.size(), Vec3::Zero()), &s, &r);
    EXPECT_EQ(s.uavs[0].status == UavStatus::kSuccess, k.success)
        << "distance " << k.distance << " speed " << k.speed;
    if (k.success) {
      EXPECT_DOUBLE_EQ(r.rewards[0], Dense(c, c.reward.step + c.reward.progress) + c.reward.success);
      EXPECT_EQ(s.uavs[0].end_step, 1);
    }
  }
}

TEST(RewardTest, PerSecondUnitScalesOnlyTheDenseTermsByDt) {
  for (RewardUnit unit : {RewardUnit::kPerStep, RewardUnit::kPerSecond}) {
    const Model model = EditedModel([unit](ScenarioConfig* c) {
      c->nce_speed = 0.0;
      c->reward = {1000.0, -700.0, -300.0, -5.0, -2.0, 3.0, unit};
    });
    const double k = unit == RewardUnit::kPerSecond ? 0.1 : 1.0;  // dt = 0.1 s
    std::vector<Vec3> a(model.config().num_uavs, Vec3::Zero());
    a[0] = Vec3(-2.0, 0, 0);  // over the limit, away from the destination
    EpisodeState s = QuietState(model);
    s.uavs[0].mission.destination = s.uavs[0].p + Vec3(1, 0, 0);
    StepResult r;
    Step(model, a, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], k * (-2.0 - 5.0));
    s = QuietState(model);
    s.uavs[0].p = Vec3(0.0, 0.0, 1.0);  // collision at the spine: the event term is not scaled
    s.uavs[0].mission.destination = s.uavs[0].p;
    std::fill(a.begin(), a.end(), Vec3::Zero());
    Step(model, a, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], k * -2.0 - 700.0);
  }
}

TEST(RewardTest, EachTermAlone) {
  const Model model = EditedModel([](ScenarioConfig* c) {
    c->nce_speed = 0.0;
    c->reward = {1000.0, -700.0, -300.0, -5.0, -2.0, 3.0};
  });
  const RewardConfig& w = model.config().reward;
  std::vector<Vec3> zero(model.config().num_uavs, Vec3::Zero());
  StepResult r;
  {  // time penalty only: hovering, destination straight ahead but not approached
    EpisodeState s = QuietState(model);
    s.uavs[0].mission.destination = s.uavs[0].p + Vec3(1, 0, 0);
    Step(model, zero, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], w.step);
  }
  {  // progress
    EpisodeState s = QuietState(model);
    s.uavs[0].mission.destination = s.uavs[0].p + Vec3(1, 0, 0);
    std::vector<Vec3> a = zero;
    a[0] = Vec3(0.5, 0, 0);
    Step(model, a, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], w.step + w.progress);
  }
  {  // limit, moving away from the destination
    EpisodeState s = QuietState(model);
    s.uavs[0].mission.destination = s.uavs[0].p + Vec3(1, 0, 0);
    std::vector<Vec3> a = zero;
    a[0] = Vec3(-2.0, 0, 0);
    Step(model, a, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], w.step + w.limit);
  }
  {  // collision with the structure while hovering
    EpisodeState s = QuietState(model);
    s.uavs[0].p = Vec3(0.0, 0.0, 1.0);  // at the spine
    s.uavs[0].mission.destination = s.uavs[0].p;
    Step(model, zero, &s, &r);
    EXPECT_DOUBLE_EQ(r.rewards[0], w.step + w.collision);
  }
}

TEST(StepTest, TimeoutEndsTheEpisodeAtTheHorizon) {
  const Model model = EditedModel([](ScenarioConfig* c) { c->horizon_steps = 3; c->nce_speed = 0; });
  EpisodeState s = QuietState(model);
  StepResult r;
  std::vector<Vec3> zero(s.uavs.size(), Vec3::Zero());
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(s.done);
    Step(model, zero, &s, &r);
  }
  EXPECT_TRUE(s.done);
  for (const UavState& u : s.uavs) {
    EXPECT_EQ(u.status, UavStatus::kTimeout);
    EXPECT_EQ(u.end_step, 3);
  }
}

TEST(MissionTest, AssignmentInvariantsOverManySeeds) {
  const Model model = PaperModel();
  const auto& pads = model.structure().pads();
  const auto& points = model.structure().region_points();
  int landings = 0, total = 0;
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    EpisodeState s;
    ResetEpisode(model, seed, static_cast<std::int64_t>(seed % 7), &s);
    ASSERT_EQ(s.uavs.size(), 6u);
    std::vector<Vec3> starts, ends;
    for (const UavState& u : s.uavs) {
      const Mission& m = u.mission;
      const Vec3& pad = pads[m.pad].landing_point;
      const Vec3& pt = points[m.region_point];
      if (m.type == MissionType::kLanding) {
        EXPECT_EQ(m.start, pt);
        EXPECT_EQ(m.destination, pad);
        ++landings;
      } else {
        EXPECT_EQ(m.start, pad);
        EXPECT_EQ(m.destination, pt);
      }
      EXPECT_EQ(u.p, m.start);
      EXPECT_EQ(u.v, Vec3::Zero());
      starts.push_back(m.start);
      ends.push_back(m.destination);
      ++total;
    }
    for (std::size_t i = 0; i < starts.size(); ++i) {
      for (std::size_t j = 0; j < starts.size(); ++j) {
        if (i != j) {
          EXPECT_NE(starts[i], starts[j]);
          EXPECT_NE(ends[i], ends[j]);
        }
        EXPECT_NE(starts[i], ends[j]);  // nobody's start is anybody's destination
      }
    }
    for (const NceState& n : s.nces) {
      for (const UavState& u : s.uavs) {
        EXPECT_GT((n.p - u.p).norm(), model.uav_nce_threshold());
      }
    }
  }
  // 1800 fair coin flips: 50 % +- 4 sigma.
  EXPECT_NEAR(double(landings) / total, 0.5, 4.0 * 0.5 / std::sqrt(double(total)));
}

TEST(NceTest, MeanSpeedOverALongRunIsTheConfiguredSpeed) {
  const Model model = EditedModel([](ScenarioConfig* c) { c->horizon_steps = 100000; });
  EpisodeState s;
  ResetEpisode(model, 3, 0, &s);
  for (UavState& u : s.uavs) u.status = UavStatus::kSuccess;  // NCEs only
  std::vector<Vec3> zero(s.uavs.size(), Vec3::Zero());
  StepResult r;
  double path = 0.0;
  const int steps = 20000;
  const Vec3 lo = model.config().airspace_lo, hi = model.config().airspace_hi;
  for (int k = 0; k < steps; ++k) {
    std::vector<Vec3> before;
    for (const NceState& n : s.nces) before.push_back(n.p);
    Step(model, zero, &s, &r);
    for (std::size_t i = 0; i < s.nces.size(); ++i) {
      path += (s.nces[i].p - before[i]).norm();
      ASSERT_TRUE((s.nces[i].p.array() >= lo.array()).all() && (s.nces[i].p.array() <= hi.array()).all());
    }
  }
  const double mean_speed = path / (steps * model.config().dt * s.nces.size());
  // Corner cutting at waypoints only ever shortens a step's chord: a tiny deficit at most.
  EXPECT_NEAR(mean_speed, 0.1, 1e-3);
  EXPECT_LE(mean_speed, 0.1 + 1e-12);
}

}  // namespace
}  // namespace vp::core
