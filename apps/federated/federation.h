#pragma once
/// Federated training at the vertiport edge (FedAvg, McMahan et al. 2017): every client is a
/// vertiport edge server with its own world (scenario, UAVs, seeds, link). Each round the
/// chosen clients train the global policy locally for E iterations with the project's trainer
/// and send it back; the server averages actor, critic and the observation normaliser's
/// statistics, weighted by local samples, and broadcasts the result. Started by
/// `mpirun -np K`, client c runs on rank c mod K; started directly, one process runs every
/// client in turn, with the same bytes after every round. No torch in this header.

#include "base/param_table.h"
#include "learning/fedavg.h"
#include "learning/trainer.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vp::ranks {
class Ranks;
}

namespace vp::federated {

/// The link between a client and the server, for the model updates (not the UAVs' link).
struct ClientLink {
  double latency_ms = 0.0;      ///< one way, per message
  double bandwidth_mbps = 0.0;  ///< 0: unlimited
  double loss = 0.0;            ///< probability that the client's update of a round is lost
};

struct Client {
  std::string name;
  std::string scenario;     ///< path (resolved against the federation file)
  std::uint64_t seed = 1;   ///< training episodes and the client's trainer
  std::string expert;       ///< controller that labels states for DAgger ("" = none)
  std::string demos;        ///< demonstrations for behaviour cloning ("" = none)
  /// Agent steps per second its edge server trains at: the simulated compute time of a round.
  double compute_rate = 20000.0;
  ClientLink link;
};

using learning::ClientUpdate;
using learning::Weighting;

struct Federation {
  std::string file;                ///< the federation file, for messages
  std::string train_config;        ///< training config shared by all clients ("" = defaults)
  std::string algo = "dream";      ///< dream | nno (must agree with train_config)
  std::string init_policy;         ///< global model of round 0 ("" = a fresh net seeded by `seed`)
  std::uint64_t seed = 1;          ///< global init, client selection and link draws
  int rounds = 10;
  int local_iterations = 2;        ///< local iterations per client per round (E)
  /// What one local iteration is: a PPO iteration, or a DAgger round (each client's expert
  /// labels the states its policy visits; the labelled data stays on the client).
  enum class LocalTraining { kPpo, kDagger } local_training = LocalTraining::kPpo;
  Weighting weighting = Weighting::kSamples;
  double participation = 1.0;      ///< fraction of clients chosen per round (at least one)
  double deadline_s = 0.0;         ///< updates arriving later are left out (0: no deadline)
  int validation_episodes = 10;
  std::uint64_t validation_seed = 2;
  std::vector<Client> clients;
  std::string held_out;            ///< scenario evaluated with the global model ("" = none)
};

/// The federation file's top-level keys and each client's keys (`vertiport params federation`).
const std::vector<io::Param<Federation>>& FederationParams();
const std::vector<io::Param<Client>>& ClientParams();

/// Reads a federation file; paths are relative to it. Bad values throw io::ConfigError.
Federation LoadFederation(const std::string& path);

/// How a run uses the federation file.
enum class Mode {
  kFederated,  ///< FedAvg across the clients
  kCentral,    ///< one trainer on the union of the clients' worlds (the clients upload data)
  kAlone,      ///< one client trains by itself (`only`), no communication
};

struct FederationRequest {
  std::string out_dir;
  bool resume = false;
  bool force = false;
  int rounds = -1;          ///< overrides the file's round count (>= 0)
  Mode mode = Mode::kFederated;
  std::string only;         ///< kAlone: the client's name
  bool progress = true;
  /// Makes a client's DAgger expert by controller name (the command's registry).
  std::function<std::unique_ptr<core::Controller>(const std::string&, const core::Model&)> make_expert;
};

/// Runs (or resumes) the federation into out_dir: federated_log.csv, policy.pt (the global
/// model), federation.json + rounds/<r>/ (checkpoint after every round). Collective over
/// `ranks`. Returns the process exit code.
int RunFederation(const Federation& federation, const FederationRequest& request, ranks::Ranks& ranks);

}  // namespace vp::federated
