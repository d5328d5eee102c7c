// A run killed after its warm start (cloning, DAgger) and one PPO iteration, resumed, equals
// the uninterrupted run bit for bit: parameters, input statistics, and every curve column but
// the wall clock. The PPO knobs that carry state across iterations (return-spread scaling, the
// learning-rate schedule, KL early stop, timeout bootstrapping) are all on. Also: DAgger's
// episodes fly the drawn worlds of density training (DaggerWorldsTest).

#include "core/demonstrations.h"
#include "core/scenario.h"
#include "core/simulator.h"
#include "learning/policy_net.h"
#include "learning/trainer.h"
#include "planners/controller_factory.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <unistd.h>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;

// Curve rows without the last column (wall_time_s).
std::vector<std::string> CurveWithoutWallTime(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(line.substr(0, line.rfind(',')));
  return rows;
}

// With 2 threads each PPO rollout is flown in two parts side by side, each with its own noise
// generator: those must carry over the resume too.
class TrainingResumeTest : public ::testing::TestWithParam<int> {};

TEST_P(TrainingResumeTest, ResumeAfterCloningDaggerAndPpoEqualsAnUninterruptedRun) {
  const fs::path dir = fs::temp_directory_path() /
                       ("vp_resume_all_phases." + std::to_string(::getpid()) + "." + std::to_string(GetParam()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scenario = (dir / "two.yaml").string();
  std::ofstream(scenario) << "name: two\nvertiport: " << fs::absolute("data/vertiport.yaml").string()
                          << "\nhorizon_steps: 30\nuav: {count: 2}\nnce: {count: 1}\n";
  const core::Model model = core::Model::Load(scenario);

  // Demonstrations of the potential field on this world (the format any controller writes).
  auto expert = planners::MakeClassicalController("potential", model);
  ASSERT_TRUE(expert);
  TrainConfig config;
  config.hidden1 = config.hidden2 = 32;
  config.episodes_per_iteration = 4;
  config.epochs = 3;
  config.minibatch = 64;
  config.threads = GetParam();
  config.bc_epochs = 2;
  config.dagger_rounds = 1;
  config.dagger_episodes = 2;
  config.dagger_epochs = 1;
  config.normalize_returns = true;
  config.bootstrap_timeouts = true;
  config.target_kl = 0.05;
  config.lr_schedule = "linear";
  config.sensing_range = 1.5;
  // The curriculum grows after every iteration (success >= 0) and each episode draws its
  // counts, so the radius and the draws must carry over the resume.
  config.curriculum_radius = 0.5;
  config.curriculum_growth = 2.0;
  config.curriculum_success = 0.0;
  config.uavs_min = 1;
  config.uavs_max = 2;
  config.nces_min = 0;
  config.nces_max = 2;
  core::Demonstrations demos;
  demos.obs.Clear();
  core::ObservationOptions options;
  options.sensing_range = config.sensing_range;
  for (int e = 0; e < 2; ++e) {
    core::EpisodeState s;
    core::ResetEpisode(model, 77, e, &s);
    expert->BeginEpisode(model, s);
    std::vector<core::Vec3> a(model.config().num_uavs);
    core::StepResult result;
    while (!s.done) {
      expert->Act(model, s, nullptr, &a);
      for (int i = 0; i < model.config().num_uavs; ++i) {
        if (!s.uavs[i].active()) continue;
        core::AppendAgentObservation(model, s, i, &demos.obs, options);
        demos.records.push_back({});
        for (int k = 0; k < 3; ++k) demos.actions.push_back(static_cast<float>(a[i][k]));
      }
      core::Step(model, a, &s, &result);
    }
  }
  const std::string demo_path = (dir / "demos.bin").string();
  core::WriteDemonstrations(demo_path, demos);

  TrainRequest first;
  first.scenario = scenario;
  first.env_steps = 1;  // the warm start, then exactly one PPO iteration
  first.seed = 3;
  first.out_dir = (dir / "interrupted").string();
  first.progress = false;
  first.bc_demos = demo_path;
  first.expert = expert.get();
  const TrainOutcome one = Train(config, first);
  ASSERT_EQ(one.iterations, 1);
  TrainRequest second = first;
  second.env_steps = 3 * one.env_steps;  // the same budget as the straight run below
  second.resume = true;
  const TrainOutcome resumed = Train(config, second);

  TrainRequest straight = first;
  straight.env_steps = 3 * one.env_steps;
  straight.out_dir = (dir / "straight").string();
  const TrainOutcome uninterrupted = Train(config, straight);
  ASSERT_GE(uninterrupted.iterations, 2);
  EXPECT_EQ(uninterrupted.iterations, resumed.iterations);
  EXPECT_EQ(uninterrupted.env_steps, resumed.env_steps);

  PolicyNet a = LoadPolicy(resumed.policy_path, nullptr);
  PolicyNet b = LoadPolicy(uninterrupted.policy_path, nullptr);
  auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  auto ba = a->named_buffers(), bb = b->named_buffers();
  for (const auto& p : ba) EXPECT_TRUE(torch::equal(p.value(), bb[p.key()])) << p.key();
  EXPECT_EQ(CurveWithoutWallTime(first.out_dir + "/learning_curve.csv"),
            CurveWithoutWallTime(straight.out_dir + "/learning_curve.csv"));

  // The determinism contract: the same binary, config, seed and thread count give the same
  // bytes; another seed gives other ones.
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  TrainRequest again = straight;
  again.out_dir = (dir / "again").string();
  Train(config, again);
  EXPECT_EQ(bytes(again.out_dir + "/policy.pt"), bytes(straight.out_dir + "/policy.pt"));
  EXPECT_EQ(CurveWithoutWallTime(again.out_dir + "/learning_curve.csv"),
            CurveWithoutWallTime(straight.out_dir + "/learning_curve.csv"));
  TrainRequest other = straight;
  other.seed = 4;
  other.out_dir = (dir / "other").string();
  Train(config, other);
  EXPECT_NE(bytes(other.out_dir + "/policy.pt"), bytes(straight.out_dir + "/policy.pt"));
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Threads, TrainingResumeTest, ::testing::Values(1, 2));

// DAgger rounds under uavs_max/nces_max label states of the drawn worlds: drawing the
// scenario's own counts changes nothing, drawing one UAV labels one UAV's states, and drawing
// no NCE leaves the NCE out of what the student observes.
TEST(DaggerWorldsTest, DaggerFliesTheDrawnWorlds) {
  const fs::path dir = fs::temp_directory_path() / ("vp_dagger_worlds." + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scenario = (dir / "three.yaml").string();
  std::ofstream(scenario) << "name: three\nvertiport: " << fs::absolute("data/vertiport.yaml").string()
                          << "\nhorizon_steps: 30\nuav: {count: 3}\nnce: {count: 1}\n";
  const core::Model model = core::Model::Load(scenario);
  auto expert = planners::MakeClassicalController("potential", model);
  ASSERT_TRUE(expert);
  // One DAgger round of 3 episodes: (states labelled, bytes of experience with the entities).
  auto labelled = [&](int uavs_min, int uavs_max, int nces_min, int nces_max) {
    TrainConfig config;
    config.hidden1 = config.hidden2 = 16;
    config.threads = 1;
    config.dagger_episodes = 3;
    config.dagger_epochs = 1;
    config.sensing_range = 3.0;
    config.uavs_min = uavs_min;
    config.uavs_max = uavs_max;
    config.nces_min = nces_min;
    config.nces_max = nces_max;
    TrainWorld world;
    world.model = &model;
    world.seed = 9;
    world.expert = expert.get();
    LocalTrainer trainer(config, {world}, 9);
    trainer.WarmStart(/*progress=*/false);  // no demonstrations, no rounds: the data set starts empty
    const IterationReport report = trainer.DaggerIterate();
    return std::make_pair(report.agent_steps, report.experience_bytes.at(0));
  };
  const auto own = labelled(0, 0, -1, -1);
  ASSERT_GT(own.first, 0);
  EXPECT_EQ(labelled(3, 3, 1, 1), own);  // the scenario's counts drawn: the same worlds
  const auto one = labelled(1, 1, -1, -1);
  EXPECT_GT(one.first, 0);
  EXPECT_LE(one.first, 3 * 30);  // 3 episodes of one UAV, at most 30 steps each
  EXPECT_LT(one.first, own.first);
  const auto no_nce = labelled(0, 0, 0, 0);
  EXPECT_NE(no_nce, own);  // the NCE is seen (3 m range) unless it is drawn away
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vp::learning
