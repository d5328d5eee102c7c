// The committed seed corpora of the LibTorch fuzz targets (tests/fuzz/corpus/fuzz_policy and
// fuzz_train_yaml) and the inputs those fuzzers found: every file gives the outcome listed here,
// a load or a one-line ConfigError that names the file and the field, so that the seeds keep
// reaching the checks they were written for. No torch in this file (a torch TU costs ~40 s).

#include "base/config_reader.h"
#include "learning/learned_controller.h"
#include "learning/trainer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;

// File name -> "" if it loads, else a part of the error message after "<path>: ".
using Outcomes = std::map<std::string, std::string>;

void ExpectOutcomes(const std::string& dir, const Outcomes& outcomes,
                    const std::function<void(const std::string&, const std::string&)>& load) {
  std::size_t seen = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string path = entry.path().string();
    const auto it = outcomes.find(name);
    if (it == outcomes.end()) {
      ADD_FAILURE() << path << ": no expected outcome listed in " << __FILE__;
      continue;
    }
    ++seen;
    try {
      load(name, path);
      EXPECT_EQ(it->second, "") << path << " loaded";
    } catch (const io::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(it->second, "") << path << ": " << what;
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(it->second), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  EXPECT_EQ(seen, outcomes.size()) << "a listed file is missing from " << dir;
}

TEST(FuzzCorpusTest, PolicySeedsLoadOrAreRefusedAtTheirCheck) {
  const Outcomes outcomes = {
      {"dream_mean.pt", ""},
      {"dream_max.pt", ""},
      {"nno_k2.pt", ""},
      {"bad_arch_version.pt", "architecture.version: value 2"},
      {"bad_arch_embedding.pt", "architecture.embedding: value 0"},
      {"bad_arch_hidden1.pt", "architecture.hidden1: value 1048576"},
      {"bad_arch_features.pt", "trained for observations of 3 ego"},
      {"bad_arch_sensing_range.pt", "architecture.sensing_range"},
      {"bad_shape.pt", "phi.4.weight: shape"},
      {"bad_nan.pt", "actor.0.weight: holds NaN"},
      {"bad_variance.pt", "ent_var: holds negative values"},
      {"bad_not_policy.pt", "architecture: no record"},
      {"bad_crc.pt", "fails its CRC-32 check"},
      {"bad_truncated.pt", "zip container"},
      {"bad_not_zip.pt", "zip container"},
      // LibTorch's unpickler would allocate a memo of 2^30 entries (16 GB): ours refuses it.
      {"bad_memo_index.pt", "data.pkl: memo index 1073741824 out of order"},
      {"bad_pickle_mark.pt", "data.pkl: MARK above the stack"},
      // Found by fuzz_policy (out-of-memory in LibTorch's Unpickler::setInput, 22 GB), CRC repaired.
      {"regression-b428ee7d.pt", "data.pkl: memo index 1389819799 out of order"},
      // A checkpoint's model.pt and optimizer.pt (`vertiport train` with hidden sizes 4, one
      // iteration): the same archive reader reads both on --resume.
      {"checkpoint_model.pt", ""},
      {"checkpoint_optimizer.pt", "architecture: no record"},
  };
  ExpectOutcomes("tests/fuzz/corpus/fuzz_policy", outcomes,
                 [](const std::string& name, const std::string& path) {
                   // The controller's loader: LoadPolicy with the kind the name says.
                   const std::string kind = name.rfind("nno", 0) == 0 ? "nno:" : "dream:";
                   EXPECT_NE(MakeLearnedController(kind + path), nullptr);
                 });
}

TEST(FuzzCorpusTest, TrainConfigSeedsLoadOrAreRefusedAtTheirField) {
  const Outcomes outcomes = {
      {"dream.yaml", ""},
      {"nno.yaml", ""},
      {"all_fields.yaml", ""},
      {"bad_adam_beta1.yaml", "adam_beta1: value '1.0' must be in [0, 1)"},
      {"bad_log_std_bounds.yaml", "log_std_min: value 2 must be below log_std_max 1"},
      {"bad_nno_k.yaml", "nno_k"},
      {"nno_presence.yaml", ""},
      {"bad_nno_presence.yaml", "nno_presence: value true needs algo nno"},
  };
  ExpectOutcomes("tests/fuzz/corpus/fuzz_train_yaml", outcomes,
                 [](const std::string&, const std::string& path) { LoadTrainConfig(path); });
}

}  // namespace
}  // namespace vp::learning
