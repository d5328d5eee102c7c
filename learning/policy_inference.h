#pragma once
/// A policy's forward pass without LibTorch's per-operation cost, for the many small batches
/// of rollouts, DAgger rounds and evaluation (a step of 1-100 agents). Internal to learning/.
///
/// It gives the same bits as PolicyNet::Forward: the same sgemm calls (the layout LibTorch's
/// Linear uses, bias copied in first, beta 1), and every element-wise step in the same float
/// operations in the same order (tests/learning/policy_inference_test.cc checks every
/// architecture bit for bit). The one transcendental, the canonical frame's atan2, is LibTorch's
/// own (DestinationQuadrant) on a tensor of the same length, since its vector and scalar paths
/// may round differently. A rollout therefore gives the same bytes with either.
///
/// A snapshot: later updates of the net are not seen. One instance per thread.

#include "core/observation.h"
#include "learning/policy_net.h"

#include <vector>

namespace vp::learning {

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
  Mlp phi_, actor_, critic_;
  std::vector<float> ego_mean_, ego_std_, ent_mean_, ent_std_;
  // Scratch, kept between calls.
  std::vector<float> ego_, entities_, head_, hidden_a_, hidden_b_, phi_in_, embedding_;
  std::vector<int> counts_, quadrant_, all_rows_;
};

}  // namespace vp::learning
