// A policy file's provenance: written by training with its phases in order, carried through a
// save and load, turned into the tables' label; a record that does not parse is refused with
// one line naming the file and the field; a file without one says so.

#include "base/config_reader.h"
#include "learning/policy_net.h"
#include "learning/provenance.h"
#include "tests/temp_dir.h"

#include <gtest/gtest.h>

#include <string>

namespace vp::learning {
namespace {

TEST(PolicyLabelTest, TheLabelSaysWhatThePolicyIs) {
  const nlohmann::json scratch = {{"encoder", "dream"}, {"phases", {{{"kind", "ppo"}, {"env_steps", 8000000}}}}};
  EXPECT_EQ(PolicyLabel(scratch, "dream"), "DREAM, PPO from scratch");
  const nlohmann::json tuned = {{"encoder", "nno"},
                                {"phases",
                                 {{{"kind", "bc"}, {"env_steps", 0}, {"expert", nullptr}},
                                  {{"kind", "dagger"}, {"env_steps", 5000}, {"expert", "potential+cbf"}},
                                  {{"kind", "ppo"}, {"env_steps", 100}}}}};
  EXPECT_EQ(PolicyLabel(tuned, "dream"), "NNO, imitation of potential+cbf, PPO-tuned");
  const nlohmann::json cloned = {{"phases", {{{"kind", "bc"}, {"env_steps", 0}, {"expert", nullptr}}}}};
  EXPECT_EQ(PolicyLabel(cloned, "dream"), "DREAM, imitation of demonstrations");
  EXPECT_EQ(PolicyLabel(nlohmann::json(), "nno"), "NNO, no provenance recorded");
}

TEST(ProvenanceTest, ItTravelsWithTheFile) {
  core::testing::ScopedTempDir dir("provenance_test");
  const std::string path = (dir.path() / "p.pt").string();
  NetConfig c;
  c.hidden1 = c.hidden2 = 8;
  PolicyNet net(c);
  SavePolicy(net, path);
  EXPECT_TRUE(ReadProvenance(path).is_null()) << "a file saved without one has none";
  const nlohmann::json record = {{"encoder", "dream"}, {"recipe", "r"}, {"phases", {{{"kind", "ppo"}, {"env_steps", 7}}}}};
  net->SetProvenance(record.dump());
  net->SetProvenance(record.dump());  // replacing it keeps one record
  SavePolicy(net, path);
  EXPECT_EQ(ReadProvenance(path), record);
  const nlohmann::json d = DescribePolicy(path);
  EXPECT_EQ(d.at("label"), "DREAM, PPO from scratch");
  EXPECT_EQ(d.at("network").at("encoder"), "dream");
  // The checkpoint path reads it too.
  PolicyNet again(c);
  LoadPolicyState("ckpt/model.pt", SerializePolicy(net), again);
  EXPECT_EQ(nlohmann::json::parse(again->provenance()), record);
}

TEST(ProvenanceTest, ARecordThatDoesNotParseIsRefusedNamingTheField) {
  core::testing::ScopedTempDir dir("provenance_test");
  const std::string path = (dir.path() / "bad.pt").string();
  NetConfig c;
  c.hidden1 = c.hidden2 = 8;
  PolicyNet net(c);
  net->SetProvenance("{\"phases\": [");
  SavePolicy(net, path);
  try {
    LoadPolicy(path, nullptr);
    FAIL() << "a broken provenance record was read";
  } catch (const io::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": provenance: value does not parse", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace vp::learning
