// PPO from random initialisation learns a non-trivial task within CI's minute: two UAVs at
// the paper's vertiport, the paper's reward with every penalty on, each mission started
// within 1 m of its destination (a landing point 0.5 m above a pad, or a point of region A).
//
// Measured with these settings (README "PPO from scratch"): the untrained policies succeed
// in 0-3 % of the 100 evaluation missions; after 150 000 env steps seeds 1-5 gave 99, 82, 15,
// 82 and 89 %, in 12-16 s each.

#include "core/runner.h"
#include "core/scenario.h"
#include "learning/learned_controller.h"
#include "learning/trainer.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;

std::string NearStartScenario(const fs::path& dir) {
  const auto path = dir / "near_start.yaml";
  std::ofstream(path) << "name: near_start\nvertiport: " << fs::absolute("data/vertiport.yaml").string()
                      << "\nhorizon_steps: 100\nuav: {count: 2, start_radius: 1.0}\nnce: {count: 0}\n";
  return path.string();
}

// A small network with a fast, low-noise start (no entropy bonus: the success bonus is the
// signal); otherwise the from-scratch recipe's PPO (data/train/dream_scratch.yaml).
TrainConfig FastConfig() {
  TrainConfig c;
  c.hidden1 = 64;
  c.hidden2 = 64;
  c.sensing_range = 1.5;
  c.init_log_std = -1.0;
  c.episodes_per_iteration = 16;
  c.epochs = 4;
  c.minibatch = 256;
  c.learning_rate = 1e-3;
  c.gamma = 0.98;
  c.entropy_coef = 0.0;
  c.reward_scale = 1.0;
  c.normalize_returns = true;
  c.bootstrap_timeouts = true;
  c.target_kl = 0.02;
  c.log_std_min = -3.0;
  c.log_std_max = 0.5;
  c.threads = 1;
  c.checkpoint_every = 1000;
  return c;
}

// Successes of the deterministic policy in 50 episodes (100 missions) of seed 99.
int Successes(const core::Model& model, const std::string& policy) {
  auto controller = MakeLearnedController("dream:" + policy);
  EXPECT_TRUE(controller);
  if (!controller) return 0;
  core::RunOptions options;
  options.episodes = 50;
  options.seed = 99;
  const core::RunResult r = core::RunEpisodes(model, controller.get(), options);
  EXPECT_EQ(r.non_finite_actions, 0);
  int successes = 0;
  for (const core::MissionRecord& m : r.missions) successes += m.outcome == core::UavStatus::kSuccess;
  return successes;
}

TEST(FromScratchTest, PpoLearnsToReachThePadsAndRegionAInUnderAMinute) {
  const core::testing::ScopedTempDir dir("from_scratch");
  const std::string scenario = NearStartScenario(dir.path());
  const core::Model model = core::Model::Load(scenario);
  int at_least_half = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    TrainRequest r;
    r.scenario = scenario;
    r.env_steps = 150000;
    r.seed = seed;
    r.out_dir = dir.File("seed" + std::to_string(seed));
    r.progress = false;
    const TrainOutcome out = Train(FastConfig(), r);
    ASSERT_FALSE(out.diverged) << "seed " << seed;
    const int successes = Successes(model, out.policy_path);
    std::printf("seed %d: %d of 100 missions succeed after %lld env steps\n", static_cast<int>(seed), successes,
                static_cast<long long>(out.env_steps));
    // Every seed learns something: above the untrained policies' 0-3 %.
    EXPECT_GE(successes, 10) << "seed " << seed;
    at_least_half += successes >= 50;
  }
  // Most seeds learn the task: two of three reach 50 %.
  EXPECT_GE(at_least_half, 2);
}

}  // namespace
}  // namespace vp::learning
