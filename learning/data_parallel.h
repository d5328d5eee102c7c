#pragma once
/// Data-parallel work on the cores of one machine, for training (internal to learning/;
/// includes torch). A batch's rows are split into `shards` contiguous parts, each part is
/// worked on by its own thread with one BLAS thread, and per-part results are combined in
/// shard order. The result therefore depends on the number of shards, never on timing: the
/// same seed and the same `threads` give the same bytes.
///
/// Why not LibTorch's intra-op threads: the networks here are small (widths 10-256), so most
/// products are too small to split well, and OpenMP threads spinning beside OpenBLAS's own made
/// two threads slower than one. Independent shards keep both cores busy on whole
/// products.

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace vp::learning {

/// [0, n) in `shards` near-equal contiguous parts (the first n % shards one row longer).
/// Never more shards than rows (so no part is empty), at least one.
class ShardPlan {
 public:
  ShardPlan(std::int64_t n, int shards);
  int count() const { return shards_; }
  std::int64_t begin(int k) const;
  std::int64_t end(int k) const { return begin(k + 1); }
  std::int64_t size(int k) const { return end(k) - begin(k); }

 private:
  std::int64_t n_;
  int shards_;
};

/// Runs fn(k) for every shard k: shard 0 on the calling thread, the others on threads kept for
/// the purpose, and waits for all. Gradient mode is the caller's on every thread. A call made
/// inside a shard, or while another thread's call runs, runs its shards one after the other on
/// the calling thread (the same result). The first exception (lowest k) is rethrown after all
/// have finished.
void RunShards(int shards, const std::function<void(int k)>& fn);

/// Gradients of `loss` with respect to `params` (undefined for a parameter the loss does not
/// use), without touching any parameter's .grad: safe to call from several threads at once.
std::vector<torch::Tensor> Gradients(const torch::Tensor& loss, const std::vector<torch::Tensor>& params);

/// LibTorch's Adam over `params`, its step shared out over shard threads: the parameters are
/// cut into up to `parts` contiguous groups of about equal element count, each with a
/// torch::optim::Adam of its own, and the groups step side by side (RunShards). Adam moves
/// each parameter from its own gradient and state alone, so the groups step as one optimiser
/// over every parameter would; a small network's step is mostly per-operation overhead, which
/// the second core halves.
class ShardedAdam {
 public:
  ShardedAdam(const std::vector<torch::Tensor>& params, const torch::optim::AdamOptions& options, int parts);

  /// One step from the shards' gradients (one gradient, or an undefined tensor, per parameter
  /// from each shard; they are summed and clipped in place, so the caller must not read them
  /// afterwards): each parameter's .grad becomes the sum of its shards' gradients in shard
  /// order (no shard: a .grad it has is zeroed, as zero_grad leaves it); the gradients are
  /// clipped to a total norm of `max_norm` by torch::nn::utils::clip_grad_norm_'s rule, over
  /// every parameter; then Adam's step. Returns the total norm before clipping (0, and no step,
  /// if no parameter has a gradient).
  double Step(const std::vector<std::vector<torch::Tensor>>& per_shard, double max_norm);

  void SetLearningRate(double lr);
  /// The options every group shares (lr, betas, eps, weight decay, amsgrad).
  const torch::optim::AdamOptions& options() const;
  void SetOptions(const torch::optim::AdamOptions& options);
  const std::vector<torch::Tensor>& params() const { return params_; }
  /// Adam's state of parameter i (null before its first step), for checkpoints.
  const torch::optim::AdamParamState* StateOf(std::size_t i) const;
  /// Replaces every parameter's state (null: none), for restoring a checkpoint.
  void SetStates(std::vector<std::unique_ptr<torch::optim::AdamParamState>> states);

 private:
  std::vector<torch::Tensor> params_;
  std::vector<int> begin_;  // first parameter of each group, and params_.size()
  std::vector<std::unique_ptr<torch::optim::Adam>> groups_;
  int group_of(std::size_t i) const;
};

}  // namespace vp::learning
