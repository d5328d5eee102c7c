// The layer in closed loop: on fixed seeds, paired with the same episodes flown without it, the
// layer must lower the collisions of `straight` (no avoidance of its own, paper scenario) and of
// DREAM's DAgger student of `potential` (dream_potential.pt, shipped as dream.pt when the margins
// were set; with the policy's 1.5 m sensing, in a dense world where it collides often) by the
// margins stated below. Measured when the margins were set (seed 11):
//   straight, 20 episodes:        none 62, ipopt 62, ipopt braking 4, cbf 0 collisions / 120
//   DREAM dense, 40 episodes:     none 31, ipopt 30, ipopt braking 7, cbf 0 / 320
// The paper's constraint alone (ipopt, b = 0) moves the next position by at most
// dt^2/2 a_max = 5 mm: it cannot act in time, and the test only asks that it does no harm.

#include "core/runner.h"
#include "learning/learned_controller.h"
#include "planners/controller_factory.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>

#include <cctype>
#include <memory>
#include <string>

namespace vp::safety {
namespace {

struct Counts {
  int missions = 0;
  int collisions = 0;
  int successes = 0;
};

std::unique_ptr<core::Controller> Make(const core::Model& model, const std::string& name) {
  if (auto c = planners::MakeClassicalController(name, model)) return c;
  return learning::MakeLearnedController(name);
}

// Episodes [0, episodes) of seed 11: disjoint from the evaluation (1) and validation (2) seeds.
Counts Fly(const core::Model& model, const std::string& controller, const std::string& safety,
           int episodes) {
  std::unique_ptr<core::Controller> c = Make(model, controller);
  if (const auto config = ParseSafetySpec(safety)) {
    SafetyConfig fixed = *config;
    fixed.ipopt.time_budget_ms = 1e4;  // no wall-clock budget: the counts are exact
    c = std::make_unique<SafetyLayer>(std::move(c), fixed);
  }
  core::RunOptions options;
  options.episodes = episodes;
  options.seed = 11;
  const core::RunResult run = core::RunEpisodes(model, c.get(), options);
  Counts n;
  for (const core::MissionRecord& m : run.missions) {
    ++n.missions;
    n.collisions += m.outcome == core::UavStatus::kCollided;
    n.successes += m.outcome == core::UavStatus::kSuccess;
  }
  return n;
}

struct Case {
  const char* controller;
  const char* safety;
  bool dense;                // 8 UAVs, 16 NCEs at 0.3 m/s instead of the paper's 6, 4, 0.1
  int episodes;
  int min_fewer_collisions;  // paired: collisions without the layer minus with it, at least
};

class ClosedLoop : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedLoop, TheLayerLowersCollisionsOnTheSameEpisodes) {
  const Case& c = GetParam();
  const core::Model model = c.dense ? core::testing::EditedModel([](core::ScenarioConfig* s) {
    s->num_uavs = 8;
    s->num_nces = 16;
    s->nce_speed = 0.3;
  })
                                    : core::testing::PaperModel();
  const Counts without = Fly(model, c.controller, "none", c.episodes);
  const Counts with = Fly(model, c.controller, c.safety, c.episodes);
  EXPECT_EQ(with.missions, without.missions);
  EXPECT_GE(without.collisions - with.collisions, c.min_fewer_collisions)
      << c.controller << " with " << c.safety << ": " << without.collisions << " -> "
      << with.collisions << " collisions of " << without.missions << " missions";
}

INSTANTIATE_TEST_SUITE_P(
    Modes, ClosedLoop,
    ::testing::Values(Case{"straight", "ipopt", false, 20, 0},
                      Case{"straight", "ipopt,braking_decel=0.5", false, 20, 40},
                      Case{"straight", "cbf", false, 20, 40},
                      Case{"dream:data/policies/dream_potential.pt", "ipopt", true, 40, 0},
                      Case{"dream:data/policies/dream_potential.pt", "ipopt,braking_decel=0.5", true, 40, 15},
                      Case{"dream:data/policies/dream_potential.pt", "cbf", true, 40, 15}),
    [](const ::testing::TestParamInfo<Case>& info) {
      std::string name = std::string(info.param.dense ? "DreamDense_" : "Straight_") +
                         info.param.safety;
      for (char& ch : name) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return name;
    });

}  // namespace
}  // namespace vp::safety
