#include "core/observation.h"

#include "test_world.h"

#include <gtest/gtest.h>

namespace vp::core {
namespace {

TEST(ObservationTest, EgoAndEntitiesAsDocumented) {
  const Model model = testing::EditedModel([](ScenarioConfig* c) { c->nce_speed = 0.0; });
  EpisodeState s = testing::QuietState(model);
  // UAV 0 at (-4, 4, 3): UAV 1 at 1.5 m, no NCE within 3 m, no structure within 3 m.
  s.uavs[0].v = Vec3(0.1, 0.2, 0.3);
  s.uavs[1].v = Vec3(-0.1, 0.0, 0.0);
  Observation obs;
  BuildObservation(model, s, &obs);
  ASSERT_EQ(obs.num_agents, 6);
  EXPECT_EQ(obs.agent_uav[0], 0);
  const float* ego = obs.ego_of(0);
  EXPECT_FLOAT_EQ(ego[2], 1.0f);   // destination 1 m above
  EXPECT_FLOAT_EQ(ego[3], -4.0f);  // p
  EXPECT_FLOAT_EQ(ego[8], 0.3f);   // v
  ASSERT_EQ(obs.num_entities(0), 2);  // UAV 1 at 1.5 m, UAV 2 at 3.0 m (surface 2.8 m)
  const float* e = obs.entity(0, 0);
  EXPECT_FLOAT_EQ(e[0], 1.0f);  // type UAV
  EXPECT_FLOAT_EQ(e[3], 1.5f);  // relative position
  EXPECT_FLOAT_EQ(e[6], -0.2f);  // relative velocity
  EXPECT_FLOAT_EQ(e[9], 0.1f);   // radius
  EXPECT_NEAR(e[14], 1.3f, 1e-6);  // surface distance
  EXPECT_LT(obs.entity(0, 0)[14], obs.entity(0, 1)[14]);  // nearest first
}

TEST(ObservationTest, StructureComponentsWithinRangeCarryTheirShape) {
  const Model model = testing::PaperModel();
  EpisodeState s = testing::QuietState(model);
  s.uavs[0].p = Vec3(1.0, 0.0, 2.0);  // above pad_upper_px
  Observation obs;
  BuildObservation(model, s, &obs);
  int structure = 0;
  bool found_pad = false;
  for (int k = 0; k < obs.num_entities(0); ++k) {
    const float* e = obs.entity(0, k);
    if (e[2] != 1.0f) continue;
    ++structure;
    EXPECT_LE(e[14], model.config().sensing_range + 1e-6);
    if (std::abs(e[3]) < 1e-6 && std::abs(e[5] + 0.6f) < 1e-6) {  // pad centre 0.6 m below
      found_pad = true;
      EXPECT_FLOAT_EQ(e[9], 0.2f);
      EXPECT_FLOAT_EQ(e[12], 1.0f);  // axis z
      EXPECT_FLOAT_EQ(e[13], 0.1f);  // half length
      EXPECT_NEAR(e[14], 0.4f, 1e-6);  // 2.0 - 1.5 - 0.1
    }
  }
  EXPECT_TRUE(found_pad);
  EXPECT_EQ(structure, 14);  // the whole vertiport is within 3 m of this point
}

TEST(ObservationTest, InactiveUavsNeitherObserveNorAreObserved) {
  const Model model = testing::PaperModel();
  EpisodeState s = testing::QuietState(model);
  s.uavs[1].status = UavStatus::kSuccess;
  Observation obs;
  BuildObservation(model, s, &obs);
  EXPECT_EQ(obs.num_agents, 5);
  for (int a = 0; a < obs.num_agents; ++a) EXPECT_NE(obs.agent_uav[a], 1);
  EXPECT_EQ(obs.num_entities(0), 1);  // only UAV 2 (at 3 m) remains... surface 2.8 m
}

TEST(ObservationTest, FeaturesStayFiniteOverRandomEpisodes) {
  const Model model = testing::PaperModel();
  Observation obs;
  for (int ep = 0; ep < 20; ++ep) {
    EpisodeState s;
    ResetEpisode(model, 2, ep, &s);
    BuildObservation(model, s, &obs);
    for (float x : obs.ego) ASSERT_TRUE(std::isfinite(x));
    for (float x : obs.entities) ASSERT_TRUE(std::isfinite(x));
    EXPECT_EQ(obs.entity_offset.back() * kEntityFeatures, static_cast<int>(obs.entities.size()));
  }
}

}  // namespace
}  // namespace vp::core
