#include "planners/reactive.h"

#include "core/metrics.h"
#include "core/runner.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>

namespace vp::planners {
namespace {

using core::Vec3;

TEST(StraightTest, ReachesAnOpenDestinationAndStopsWithinEpsSpd) {
  const core::Model model = core::testing::EditedModel([](core::ScenarioConfig* c) {
    c->num_uavs = 1;
    c->num_nces = 0;
  });
  core::EpisodeState s = core::testing::QuietState(model);
  s.uavs[0].p = Vec3(-3.0, -3.0, 4.0);
  s.uavs[0].mission.destination = Vec3(2.0, 1.0, 3.0);
  StraightController c;
  core::StepResult r;
  std::vector<Vec3> a(1);
  for (int k = 0; k < 500 && !s.done; ++k) {
    c.Act(model, s, nullptr, &a);
    EXPECT_LE(a[0].norm(), model.config().a_max + 1e-12);
    core::Step(model, a, &s, &r);
    EXPECT_FALSE(r.limit_exceeded[0]) << "step " << k;
  }
  EXPECT_EQ(s.uavs[0].status, core::UavStatus::kSuccess);
  // 5.2 m at <= 0.9 m/s with accelerating and braking phases: under 10 s.
  EXPECT_LT(s.uavs[0].end_step * model.config().dt, 10.0);
}

TEST(PotentialTest, BeatsStraightOnThePaperScenario) {
  const core::Model model = core::testing::PaperModel();
  core::RunOptions o;
  o.episodes = 20;
  o.seed = 8;
  StraightController straight;
  PotentialController potential;
  const core::RunSummary s = core::Summarise(core::RunEpisodes(model, &straight, o));
  const core::RunSummary p = core::Summarise(core::RunEpisodes(model, &potential, o));
  EXPECT_GT(p.successes, s.successes + 20) << "potential " << p.successes << " straight " << s.successes;
  EXPECT_LT(p.uav_structure, s.uav_structure);
}

TEST(PotentialTest, LowerPadsGetASideApproachUpperPadsDoNot) {
  const core::Model model = core::testing::PaperModel();
  const auto& st = model.structure();
  for (int pad = 0; pad < static_cast<int>(st.pads().size()); ++pad) {
    Vec3 w;
    const bool lower = st.pads()[pad].landing_point.z() < 1.0;
    EXPECT_EQ(PadApproachPoint(model, pad, 1.9, &w), lower);
    if (lower) {
      EXPECT_NEAR(std::hypot(w.x(), w.y()), 1.9, 1e-12);
      EXPECT_DOUBLE_EQ(w.z(), st.pads()[pad].landing_point.z());
      // The corridor from the waypoint to the landing point is clear of the structure.
      for (double f = 0.0; f <= 1.0; f += 0.01) {
        const Vec3 q = w + f * (st.pads()[pad].landing_point - w);
        EXPECT_GT(st.PointDistance(q).signed_distance, model.structure_threshold()) << q.transpose();
      }
    }
  }
}

}  // namespace
}  // namespace vp::planners
