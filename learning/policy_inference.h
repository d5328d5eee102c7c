#pragma once
/// A policy's forward pass without LibTorch's per-operation cost, for rollouts, DAgger rounds,
/// evaluation (steps of 1-100 agents) and re-evaluating a rollout (up to 4 096 rows); and the
/// inputs of training's forward, built by the same code. Internal to learning/.
///
/// It agrees with PolicyNet::Forward within 1e-5 relative (tests/learning/policy_inference_test.cc
/// checks every architecture): the same sgemm calls in the layout LibTorch's Linear uses, and
/// the element-wise steps in the same order. Nothing relies on the two giving the same bits:
/// determinism means the same binary, config, seed and thread count give the same bytes.
///
/// A snapshot: later updates of the net are not seen. One instance per thread.

#include "core/observation.h"
#include "learning/policy_net.h"

#include <cstdint>
#include <vector>

namespace vp::learning {

/// Agent rows of an observation as the layers' inputs: in the canonical frame (when the net has
/// it), normalised, an NNO's slots filled. Both forward passes start from it: PolicyInference's
/// and, for training, PolicyNetImpl::Forward(const PolicyInputs&).
/// Every feature is in the canonical frame (when on) and normalised. `entities` is the
/// builder's working copy, which neither forward reads; `ego` is read by a DeepSet's heads.
struct PolicyInputs {
  std::int64_t rows = 0;
  std::vector<float> ego;                ///< rows x kEgoFeatures
  std::vector<float> entities;           ///< the rows' entities, concatenated, x kEntityFeatures
  std::vector<float> counts;             ///< entities per row, float: the mean pooling's divisor
  std::vector<std::int64_t> quadrant;    ///< canonical frame: each row's (DestinationQuadrant)
  std::vector<float> phi_in;             ///< DeepSet: entities x (6 + 15), [p_i, v_i, o_k]
  std::vector<std::int64_t> entity_row;  ///< DeepSet: the row of each entity
  std::vector<float> nno_head;           ///< NNO: rows x the head's input, [ego, slots]
};

/// A net's input side (its configuration and a snapshot of its normalisation statistics),
/// computed as PolicyNetImpl::Forward(const ObsBatch&) computes it, bit for bit. Build is const:
/// threads may share one builder.
class PolicyInputBuilder {
 public:
  explicit PolicyInputBuilder(PolicyNet& net);

  /// Agent rows `rows` of `obs` into `out` (its buffers reused).
  void Build(const core::Observation& obs, const std::vector<int>& rows, PolicyInputs* out) const;

 private:
  NetConfig config_;
  std::vector<float> ego_mean_, ego_std_, ent_mean_, ent_std_;
};

class PolicyInference {
 public:
  explicit PolicyInference(PolicyNet& net);

  /// Gaussian means (rows x 3) and values (rows) of agent rows `rows` of `obs`.
  void Forward(const core::Observation& obs, const std::vector<int>& rows, std::vector<float>* mean,
               std::vector<float>* value);
  /// The same for every agent row of `obs`.
  void Forward(const core::Observation& obs, std::vector<float>* mean, std::vector<float>* value);

 private:
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> weight, bias;  // weight out x in, row-major (LibTorch's layout)
  };
  using Mlp = std::vector<Layer>;  // ReLU between layers

  static Mlp CopyMlp(torch::nn::Sequential& net);
  // y (n x out) = mlp(x (n x in)); buffers reused.
  void RunMlp(const Mlp& mlp, const float* x, int n, std::vector<float>* y);
  void RotateOutputBack(float* mean, int n) const;

  NetConfig config_;
  PolicyInputBuilder input_builder_;
  Mlp phi_, actor_, critic_;
  // Scratch, kept between calls.
  PolicyInputs inputs_;
  std::vector<float> head_, hidden_a_, hidden_b_, embedding_;
  std::vector<int> all_rows_;
};

}  // namespace vp::learning
