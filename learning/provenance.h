#pragma once
/// A policy file's provenance: how the policy was made, so that every learned row can say what
/// it is. JSON, stored in the file (PolicyNetImpl::SetProvenance) by `vertiport train`:
///
///   schema_version   1
///   encoder          "dream" | "nno"
///   recipe           the training config's name (its file's stem; "defaults" without one)
///   phases           in order, each {kind: "bc" | "dagger" | "ppo", env_steps, expert?, ...}:
///                    behaviour cloning (env_steps 0, its demonstrations and samples), DAgger
///                    (rounds, the environment steps flown, the expert that labelled them), PPO
///                    (environment steps); a policy fine-tuned from another one lists that one's
///                    phases first
///   training_worlds  {scenario, seed, drawn: {uavs: [min, max], nces: [min, max]} | null,
///                    curriculum_radius}
///   seed             the training seed
///   commit           the binary's commit ("unknown" outside a git checkout)
///   init_policy      the file training started from, or null
///
/// No torch in this header.

#include <nlohmann/json.hpp>

#include <string>

namespace vp::learning {

constexpr int kProvenanceSchema = 1;

/// The label a table shows for a policy: "DREAM, PPO from scratch", "NNO, imitation of
/// potential+cbf, PPO-tuned", "DREAM, imitation of potential" or, for a file without
/// provenance, "DREAM, no provenance recorded". `encoder` names the network when the record
/// does not.
std::string PolicyLabel(const nlohmann::json& provenance, const std::string& encoder);

/// The provenance record of a policy file (null for a file without one), read with the
/// policy-file reader; the file must be a valid policy. Throws io::ConfigError like LoadPolicy.
nlohmann::json ReadProvenance(const std::string& path);

/// What `vertiport describe-policy --json` prints: {file, label, network: {encoder, hidden,
/// sensing_range_m, canonical_frame, embedding | nno_k}, provenance (null if none)}.
nlohmann::json DescribePolicy(const std::string& path);

}  // namespace vp::learning
