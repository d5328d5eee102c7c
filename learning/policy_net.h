#pragma once
/// LibTorch networks of the learned controllers. Internal to learning/: this header includes
/// torch and must never be included from another module's header.
///
///   DREAM: DeepSet encoder phi: [p_i, v_i, o_k] (6 + 15) -> 128 -> 256 -> 10 (ReLU), pooled over
///          the observed set (mean by default; sum, max), then actor/critic heads
///          [destination - p, p, v, embedding] (9 + 10) -> 128 -> 256 -> 3 | 1.
///   NNO:   the k nearest entities' features (k x 15, nearest first, zero-padded; k x 16 with
///          a presence flag per slot), concatenated with the ego vector, through the same
///          heads: the encoder is the only difference.
/// Inputs are normalised with running statistics kept as buffers, so they travel with the model.

#include "core/observation.h"

#include <torch/torch.h>

#include <string>
#include <vector>

namespace vp::learning {

enum class EncoderKind : std::int64_t { kDeepSet = 0, kNno = 1 };
enum class Pooling : std::int64_t { kMean = 0, kSum = 1, kMax = 2 };

const char* ToString(EncoderKind kind);

/// Architecture; stored in the policy file and checked on load.
struct NetConfig {
  EncoderKind encoder = EncoderKind::kDeepSet;
  Pooling pooling = Pooling::kMean;
  int hidden1 = 128;
  int hidden2 = 256;
  int embedding = 10;         ///< DeepSet output size
  int nno_k = 5;              ///< NNO: entities kept
  double sensing_range = 3.0; ///< m, observation range the policy was trained with
  double init_log_std = -0.5; ///< initial log standard deviation of the Gaussian policy
  /// Observe and act in the destination's quadrant frame: every vector is rotated about the
  /// vertical by the multiple of 90 degrees that brings the destination into the sector
  /// [-45, 45) degrees of +x, and the action is rotated back. On a vertiport with 4-fold
  /// symmetry (the paper's) the four pads of a layer become one task; the information is the
  /// same (the rotation is read off the ego features).
  bool canonical_frame = false;
  /// NNO: each slot carries a presence flag (1 = an entity, 0 = empty) beside its 15 features.
  /// Without it an empty slot is all zeros after normalisation, the same input as an entity
  /// at the running mean.
  bool nno_presence = false;
};

/// A batch of agents' observations as tensors (normalisation happens inside the net).
struct ObsBatch {
  torch::Tensor ego;           ///< B x kEgoFeatures
  torch::Tensor entities;      ///< E x kEntityFeatures, agents' entities concatenated
  torch::Tensor entity_agent;  ///< E, int64: agent row of each entity
  torch::Tensor counts;        ///< B, float: entities per agent
  std::int64_t size() const { return ego.size(0); }
};

/// Builds an ObsBatch from agent rows `rows` of an observation (all rows if empty).
ObsBatch MakeBatch(const core::Observation& obs, const std::vector<int>& rows = {});

/// The quadrant q (int64, 0-3) of each destination (dx, dy), relative to the world frame's
/// origin: azimuth in [-45, 45) + q x 90 degrees, with a tolerance (1e-3 rad) so that
/// destinations on a diagonal (region A's corner points) stay in one quadrant for the whole
/// flight despite rounding. The canonical frame's rotation.
torch::Tensor DestinationQuadrant(const torch::Tensor& dx, const torch::Tensor& dy);

class PolicyInference;
class PolicyInputBuilder;
struct PolicyInputs;

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const NetConfig& config);

  /// Gaussian mean (B x 3, m/s^2 before projection onto the a_max ball) and value (B). The
  /// reference in LibTorch operations that PolicyInference and the forward below are tested
  /// against, bit for bit.
  std::pair<torch::Tensor, torch::Tensor> Forward(const ObsBatch& batch);
  /// The same from inputs a PolicyInputBuilder of this net made (the same bits, without
  /// LibTorch's operations on the inputs): training's forward. The tensors read `inputs` in
  /// place, so it must outlive the backward pass and every tensor of the graph (a loss whose
  /// graph was only partly differentiated still holds the inputs).
  std::pair<torch::Tensor, torch::Tensor> Forward(const PolicyInputs& inputs);
  /// The set embedding (B x embedding) of a DeepSet net, for tests.
  torch::Tensor Embed(const ObsBatch& batch);

  /// Adds a batch to the running normalisation statistics.
  void UpdateNormalizer(const ObsBatch& batch);

  const NetConfig& config() const { return config_; }
  /// Parameters of the value head alone (critic warm-up).
  std::vector<torch::Tensor> critic_parameters() const { return critic_->parameters(); }
  torch::Tensor log_std;  ///< 3, state-independent

  /// How the policy was made (learning/provenance.h), as JSON text; "" for a file without one.
  std::string provenance() const;
  /// Sets it; saved with the policy (a uint8 buffer "provenance").
  void SetProvenance(const std::string& json);

 private:
  torch::Tensor NormEgo(const torch::Tensor& ego) const;
  torch::Tensor NormEntities(const torch::Tensor& entities) const;
  torch::Tensor Features(const ObsBatch& batch);  // head input
  // The DeepSet's pooled embedding given the batch's normalised ego features (shared with the
  // head input, so they are normalised once per forward).
  torch::Tensor Pool(const ObsBatch& batch, const torch::Tensor& ego);
  // The encoder's outputs h (E x embedding) pooled per row (`rows` of them): entity_row (E,
  // int64) gives each one's row, counts (rows, float) the set sizes.
  torch::Tensor PoolSets(const torch::Tensor& h, const torch::Tensor& entity_row,
                         const torch::Tensor& counts, std::int64_t rows) const;
  /// The batch in the destination's quadrant frame, and each agent's quadrant (B, int64: the
  /// world frame is the canonical one rotated by quadrant x 90 degrees).
  std::pair<ObsBatch, torch::Tensor> ToCanonical(const ObsBatch& batch) const;

  friend class PolicyInference;     // reads the layers it copies
  friend class PolicyInputBuilder;  // reads the statistics it copies

  NetConfig config_;
  torch::nn::Sequential phi_{nullptr}, actor_{nullptr}, critic_{nullptr};
  // Running statistics (Chan et al. parallel update), as buffers so save/load carries them.
  torch::Tensor ego_mean_, ego_var_, ego_count_;
  torch::Tensor ent_mean_, ent_var_, ent_count_;
  torch::Tensor provenance_;  // undefined until SetProvenance
};
TORCH_MODULE(PolicyNet);

/// The policy file's bytes (a LibTorch zip archive), serialised in memory.
std::string SerializePolicy(PolicyNet& net);
/// Writes the net (parameters, buffers, architecture) atomically to `path`.
void SavePolicy(PolicyNet& net, const std::string& path);
/// Loads a policy file; throws io::ConfigError if missing, not a policy, of another encoder
/// kind than `expected` (unless null) or built for other observation sizes.
PolicyNet LoadPolicy(const std::string& path, const EncoderKind* expected);
/// Restores a checkpoint's model file (`bytes`, SerializePolicy's format; `where` names it in
/// messages) into `net`, read by the policy-file reader: its architecture must be the net's, and
/// every tensor's shape, type and values are checked before anything is copied. Throws
/// io::ConfigError "<where>: <tensor or field>: <what>".
void LoadPolicyState(const std::string& where, const std::string& bytes, PolicyNet& net);

/// Sets LibTorch's intra-op threads and, when the BLAS is OpenBLAS, its own thread count: an
/// OpenBLAS that keeps one thread per core splits some products differently, so the same seed
/// would give other bits in one process than under mpirun (which binds a rank to one core).
/// Also (once per process, glibc) keeps freed buffers in the heap instead of returning them to
/// the kernel, so a training step does not page-fault its tensors in again.
void SetComputeThreads(int threads);

/// Diagonal Gaussian log-density of u under N(mean, exp(log_std)^2), summed over the 3 axes.
torch::Tensor GaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean,
                              const torch::Tensor& log_std);

}  // namespace vp::learning
