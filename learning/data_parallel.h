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

/// One optimiser step from the shards' gradients, as the library makes it: opt.zero_grad();
/// each parameter's .grad = the sum of the shards' gradients in shard order (a parameter no
/// shard has a gradient for keeps zero_grad's); torch::nn::utils::clip_grad_norm_(params,
/// max_norm); opt.step(). `per_shard` holds one gradient (or an undefined tensor) per
/// parameter from each shard. Returns the total gradient norm before clipping (0 if no
/// parameter has a gradient, and then no step is taken).
double StepOptimiser(torch::optim::Adam& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<std::vector<torch::Tensor>>& per_shard, double max_norm);

}  // namespace vp::learning
