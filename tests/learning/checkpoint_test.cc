// A trainer's checkpoint: saved and restored into a fresh trainer it gives back the same
// files; state.json's schema version 1 (no field) and 2 are read, a later one is refused in
// one line naming the file and field; a file of the set missing is named.

#include "base/config_reader.h"
#include "base/manifested_directory.h"
#include "core/scenario.h"
#include "learning/trainer.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scenario_ = (dir_.path() / "two.yaml").string();
    std::ofstream(scenario_) << "name: two\nvertiport: " << fs::absolute("data/vertiport.yaml").string()
                             << "\nhorizon_steps: 20\nuav: {count: 2}\nnce: {count: 1}\n";
    model_ = std::make_unique<core::Model>(core::Model::Load(scenario_));
    config_.hidden1 = config_.hidden2 = 16;
    config_.episodes_per_iteration = 2;
    config_.threads = 2;
  }
  LocalTrainer MakeTrainer() {
    TrainWorld world;
    world.model = model_.get();
    world.seed = 5;
    return LocalTrainer(config_, {world}, 5);
  }
  static std::string& FileOf(io::NamedFiles& files, const std::string& name) {
    for (auto& [n, bytes] : files) {
      if (n == name) return bytes;
    }
    throw std::runtime_error("no " + name);
  }

  core::testing::ScopedTempDir dir_{"checkpoint_test"};
  std::string scenario_;
  std::unique_ptr<core::Model> model_;
  TrainConfig config_;
};

TEST_F(CheckpointTest, RestoredIntoAFreshTrainerItSavesTheSameFiles) {
  LocalTrainer trained = MakeTrainer();
  ASSERT_FALSE(trained.Iterate().diverged);
  const io::NamedFiles saved = trained.SaveState();
  LocalTrainer fresh = MakeTrainer();
  fresh.LoadState(saved, "ckpt");
  EXPECT_EQ(fresh.SaveState(), saved);
  EXPECT_EQ(fresh.iteration(), 1);
  // And both go on the same way.
  ASSERT_FALSE(trained.Iterate().diverged);
  ASSERT_FALSE(fresh.Iterate().diverged);
  EXPECT_EQ(fresh.PolicyFileBytes(), trained.PolicyFileBytes());
}

TEST_F(CheckpointTest, StateSchemaVersionsOneAndTwoAreReadALaterOneIsRefused) {
  LocalTrainer trained = MakeTrainer();
  ASSERT_FALSE(trained.Iterate().diverged);
  io::NamedFiles files = trained.SaveState();
  nlohmann::json state = nlohmann::json::parse(FileOf(files, "state.json"));
  EXPECT_EQ(state.at("schema_version"), 2);

  state.erase("schema_version");  // version 1
  FileOf(files, "state.json") = state.dump();
  LocalTrainer v1 = MakeTrainer();
  EXPECT_NO_THROW(v1.LoadState(files, "ckpt"));
  EXPECT_EQ(v1.iteration(), 1);

  state["schema_version"] = 3;
  FileOf(files, "state.json") = state.dump();
  LocalTrainer v3 = MakeTrainer();
  try {
    v3.LoadState(files, "ckpt");
    FAIL() << "a version 3 state was read";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ckpt/state.json: schema_version: value 3 is not supported (this build reads 1-2)"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(CheckpointTest, AMissingFileIsNamed) {
  LocalTrainer trained = MakeTrainer();
  io::NamedFiles files = trained.SaveState();
  files.erase(files.begin() + 1);  // optimizer.pt
  LocalTrainer fresh = MakeTrainer();
  try {
    fresh.LoadState(files, "ckpt");
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("optimizer.pt missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vp::learning
