// The shipped policies load and fly: 5 episodes of the paper scenario (30 missions, seed 1)
// each, with a loose floor. Their measured figures (README "Shipped policies") come from 100.

#include "core/runner.h"
#include "core/scenario.h"
#include "learning/learned_controller.h"

#include <gtest/gtest.h>

#include <string>

namespace vp::learning {
namespace {

// Successes of the 30 missions of 5 paper episodes (seed 1); no non-finite action.
int SuccessesInFiveEpisodes(const std::string& spec) {
  const core::Model model = core::Model::Load("data/scenarios/paper.yaml");
  auto controller = MakeLearnedController(spec);
  EXPECT_TRUE(controller);
  if (!controller) return 0;
  core::RunOptions options;
  options.episodes = 5;
  options.seed = 1;
  const core::RunResult r = core::RunEpisodes(model, controller.get(), options);
  EXPECT_EQ(r.missions.size(), 30u);
  EXPECT_EQ(r.non_finite_actions, 0);
  int successes = 0;
  for (const core::MissionRecord& m : r.missions) successes += m.outcome == core::UavStatus::kSuccess;
  return successes;
}

class ShippedPolicyTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedPolicyTest, FliesFiveEpisodesAtAFloorOf80PercentSuccess) {
  EXPECT_GE(SuccessesInFiveEpisodes(GetParam()), 24) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Policies, ShippedPolicyTest,
                         ::testing::Values("dream:data/policies/dream.pt", "nno:data/policies/nno.pt",
                                           "dream:data/policies/dream_finetuned.pt",
                                           "dream:data/policies/dream_density.pt",
                                           "nno:data/policies/nno_density.pt",
                                           "dream:data/policies/dream_potential.pt",
                                           "nno:data/policies/nno_potential.pt"));

// The from-scratch policies (README "PPO from scratch"): DREAM scores 92.0 % on 100 episodes
// and 27 of these 30 missions (the one shipped before: 90.7 % and 29), so its floor is 22.
// NNO, trained the same way with the same budget, scores 44.3 % and 15 of these 30 (at 4e6
// steps: 25.7 % and 6): its floor is 3 (an NNO shipped before, 1.3 %, scored 0 here).
TEST(ShippedScratchPolicyTest, FlyFiveEpisodesAboveTheirFloors) {
  EXPECT_GE(SuccessesInFiveEpisodes("dream:data/policies/dream_scratch.pt"), 22);
  EXPECT_GE(SuccessesInFiveEpisodes("nno:data/policies/nno_scratch.pt"), 3);
}

}  // namespace
}  // namespace vp::learning
