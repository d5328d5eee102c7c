// The shipped policies load and fly: 5 episodes of the paper scenario (30 missions, seed 1)
// each, with a loose floor. Their measured figures (README "Shipped policies") come from 100.

#include "core/runner.h"
#include "core/scenario.h"
#include "learning/learned_controller.h"

#include <gtest/gtest.h>

#include <string>

namespace vp::learning {
namespace {

class ShippedPolicyTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedPolicyTest, FliesFiveEpisodesAtAFloorOf80PercentSuccess) {
  const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  auto controller = MakeLearnedController(GetParam());
  ASSERT_TRUE(controller);
  core::RunOptions options;
  options.episodes = 5;
  options.seed = 1;
  const core::RunResult r = core::RunEpisodes(model, controller.get(), options);
  ASSERT_EQ(r.missions.size(), 30u);
  int successes = 0;
  for (const core::MissionRecord& m : r.missions) successes += m.outcome == core::UavStatus::kSuccess;
  EXPECT_GE(successes, 24) << GetParam();
  EXPECT_EQ(r.non_finite_actions, 0);
}

INSTANTIATE_TEST_SUITE_P(Policies, ShippedPolicyTest,
                         ::testing::Values("dream:data/policies/dream.pt", "nno:data/policies/nno.pt",
                                           "dream:data/policies/dream_finetuned.pt"));

}  // namespace
}  // namespace vp::learning
