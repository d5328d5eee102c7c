#include "learning/provenance.h"

#include "learning/policy_net.h"

#include <set>

namespace vp::learning {

std::string PolicyLabel(const nlohmann::json& provenance, const std::string& encoder) {
  std::string name = provenance.is_object() ? provenance.value("encoder", encoder) : encoder;
  for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!provenance.is_object() || !provenance.contains("phases") || !provenance["phases"].is_array()) {
    return name + ", no provenance recorded";
  }
  bool ppo = false;
  std::string expert;  // of the last imitation phase
  bool imitation = false;
  for (const nlohmann::json& phase : provenance["phases"]) {
    const std::string kind = phase.value("kind", "");
    if (kind == "ppo") ppo = true;
    if (kind == "bc" || kind == "dagger") {
      imitation = true;
      const nlohmann::json e = phase.value("expert", nlohmann::json());
      expert = e.is_string() ? e.get<std::string>() : "demonstrations";
    }
  }
  if (!imitation) return name + (ppo ? ", PPO from scratch" : ", untrained");
  return name + ", imitation of " + expert + (ppo ? ", PPO-tuned" : "");
}

nlohmann::json ReadProvenance(const std::string& path) {
  PolicyNet net = LoadPolicy(path, nullptr);
  const std::string text = net->provenance();
  return text.empty() ? nlohmann::json() : nlohmann::json::parse(text);
}

nlohmann::json DescribePolicy(const std::string& path) {
  PolicyNet net = LoadPolicy(path, nullptr);
  const NetConfig& c = net->config();
  const std::string encoder = c.encoder == EncoderKind::kNno ? "nno" : "dream";
  const std::string text = net->provenance();
  const nlohmann::json provenance = text.empty() ? nlohmann::json() : nlohmann::json::parse(text);
  nlohmann::json network = {{"encoder", encoder},
                            {"hidden", {c.hidden1, c.hidden2}},
                            {"sensing_range_m", c.sensing_range},
                            {"canonical_frame", c.canonical_frame}};
  if (c.encoder == EncoderKind::kNno) {
    network["nno_k"] = c.nno_k;
  } else {
    network["embedding"] = c.embedding;
  }
  return {{"file", path}, {"label", PolicyLabel(provenance, encoder)}, {"network", network}, {"provenance", provenance}};
}

}  // namespace vp::learning
