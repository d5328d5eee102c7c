#pragma once
/// FedAvg's arithmetic (McMahan et al. 2017) on a policy's flat parameters: the weighted mean
/// of the clients' updates, their input normalisers merged as if one process had seen every
/// client's data, and the wire format of one update. The federated command (apps/federated/)
/// adds the rounds, the clients' worlds and the MPI plumbing. No torch in this header.

#include "learning/trainer.h"

#include <string>
#include <vector>

namespace vp::learning {

enum class Weighting { kSamples, kUniform };

/// The normaliser statistics of the data two sets summarise together (per feature,
/// io::MergeMoments).
PolicyParameters::Moments Combine(const PolicyParameters::Moments& a, const PolicyParameters::Moments& b);
/// The statistics of the data `whole` summarises beyond `part` (whole = Combine(part, rest)).
/// Zero count if whole adds nothing.
PolicyParameters::Moments Remove(const PolicyParameters::Moments& whole, const PolicyParameters::Moments& part);

struct ClientUpdate {
  PolicyParameters params;
  double samples = 0.0;  ///< agent steps trained on this round
};

/// FedAvg: the weighted mean of the updates' weights (by samples, or uniform), accumulated in
/// double in the order given; the normaliser statistics of `global` merged with what each
/// update added to them. No update: `global` unchanged. Mismatched sizes throw
/// std::invalid_argument.
PolicyParameters Average(const PolicyParameters& global, const std::vector<ClientUpdate>& updates,
                         Weighting weighting);

class PolicyNet;  // policy_net.h (torch)

/// A net's parameters in registration order (log std included) and its normaliser's
/// statistics as flat buffers, what FedAvg averages; and back into a net of the same
/// architecture (std::invalid_argument if they do not fit it).
PolicyParameters FlatParameters(PolicyNet& net);
void SetFlatParameters(const PolicyParameters& p, PolicyNet& net);

/// The wire format of one update or global model (what the link carries and is accounted):
/// magic, samples, weights, both normalisers, CRC-32. Unpack throws io::ConfigError
/// "federated message: byte <offset>: <what>" for anything else.
std::string Pack(const ClientUpdate& update);
ClientUpdate Unpack(const std::string& bytes);

}  // namespace vp::learning
