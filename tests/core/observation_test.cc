#include "core/observation.h"

#include "test_world.h"

#include <gtest/gtest.h>

namespace vp::core {
namespace {

namespace ef = entity_feature;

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
  EXPECT_FLOAT_EQ(e[ef::kTypeOneHot + static_cast<int>(EntityType::kUav)], 1.0f);
  EXPECT_FLOAT_EQ(e[ef::kRelativePosition], 1.5f);
  EXPECT_FLOAT_EQ(e[ef::kRelativeVelocity], -0.2f);
  EXPECT_FLOAT_EQ(e[ef::kRadius], 0.1f);
  EXPECT_NEAR(e[ef::kSurfaceDistance], 1.3f, 1e-6);
  EXPECT_LT(obs.entity(0, 0)[ef::kSurfaceDistance], obs.entity(0, 1)[ef::kSurfaceDistance]);  // nearest first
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
    if (e[ef::kTypeOneHot + static_cast<int>(EntityType::kStructure)] != 1.0f) continue;
    ++structure;
    EXPECT_LE(e[ef::kSurfaceDistance], model.config().sensing_range + 1e-6);
    const float* rel_p = e + ef::kRelativePosition;
    if (std::abs(rel_p[0]) < 1e-6 && std::abs(rel_p[2] + 0.6f) < 1e-6) {  // pad centre 0.6 m below
      found_pad = true;
      EXPECT_FLOAT_EQ(e[ef::kRadius], 0.2f);
      EXPECT_FLOAT_EQ(e[ef::kAxis + 2], 1.0f);  // axis z
      EXPECT_FLOAT_EQ(e[ef::kHalfLength], 0.1f);
      EXPECT_NEAR(e[ef::kSurfaceDistance], 0.4f, 1e-6);  // 2.0 - 1.5 - 0.1
    }
  }
  EXPECT_TRUE(found_pad);
  EXPECT_EQ(structure, 14);  // the whole vertiport is within 3 m of this point
}

// The scenario's range applies when the options name none; a range given (a learned policy's)
// is used as given, even one the old "-1 = the scenario's" sentinel would have replaced.
TEST(ObservationTest, AGivenRangeIsUsedAsGivenAndOnlyAnAbsentOneIsTheScenarios) {
  const Model model = testing::EditedModel([](ScenarioConfig* c) { c->nce_speed = 0.0; });
  EpisodeState s = testing::QuietState(model);  // UAV 0: UAV 1 at 1.3 m, UAV 2 at 2.8 m (surface)
  auto entities = [&](const ObservationOptions& options) {
    Observation obs;
    obs.Clear();
    AppendAgentObservation(model, s, 0, &obs, options);
    return obs.num_entities(0);
  };
  ObservationOptions options;
  EXPECT_EQ(options.RangeFor(model.config()), 3.0);
  EXPECT_EQ(entities(options), 2);
  options.sensing_range = 2.0;
  EXPECT_EQ(options.RangeFor(model.config()), 2.0);
  EXPECT_EQ(entities(options), 1);
  options.sensing_range = 0.0;  // nothing within 0 m of the surface
  EXPECT_EQ(entities(options), 0);
  s.uavs[1].p = s.uavs[0].p + Vec3(0.15, 0.0, 0.0);  // overlapping: surface distance -0.05 m
  EXPECT_EQ(entities(options), 1);
}

// Cutting an observation built with a wider range at the feature kSurfaceDistance by
// InSensingRange (what learning::LoadDemoSet does to demonstrations) gives exactly the
// observation built with the narrower range.
TEST(ObservationTest, CuttingAWideObservationAtARangeEqualsObservingWithThatRange) {
  const Model model = testing::PaperModel();
  int cut_somewhere = 0;
  for (int ep = 0; ep < 10; ++ep) {
    EpisodeState s;
    ResetEpisode(model, 3, ep, &s);
    for (double range : {0.5, 1.5}) {
      ObservationOptions narrow;
      narrow.sensing_range = range;
      Observation wide, direct;
      BuildObservation(model, s, &wide);
      BuildObservation(model, s, &direct, narrow);
      ASSERT_EQ(wide.num_agents, direct.num_agents);
      for (int a = 0; a < wide.num_agents; ++a) {
        std::vector<float> cut;
        for (int k = 0; k < wide.num_entities(a); ++k) {
          const float* e = wide.entity(a, k);
          if (InSensingRange(e[ef::kSurfaceDistance], range)) cut.insert(cut.end(), e, e + kEntityFeatures);
        }
        cut_somewhere += wide.num_entities(a) > direct.num_entities(a);
        const float* d = direct.entity(a, 0);
        ASSERT_EQ(cut, std::vector<float>(d, d + direct.num_entities(a) * kEntityFeatures)) << ep << " " << a;
      }
    }
  }
  EXPECT_GT(cut_somewhere, 0);  // the narrower range did drop entities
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
