#pragma once
/// Data-parallel work on the cores of one machine, for training (internal to learning/;
/// includes torch). A batch's rows are split into `shards` contiguous parts, each part is
/// worked on by its own thread with one BLAS thread, and per-part results are combined in
/// shard order. The result therefore depends on the number of shards, never on timing: the
/// same seed and the same `threads` give the same bytes.
///
/// Why not LibTorch's intra-op threads: the networks here are small (widths 10-256), so most
/// products are too small to split well, and OpenMP threads spinning beside OpenBLAS's own made
/// two threads slower than one (issue 11). Independent shards keep both cores busy on whole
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

/// clip_grad_norm_'s coefficient, clamp(max_norm / (total_norm + 1e-6), max = 1), in the float
/// operations LibTorch runs for it on a 0-dim float tensor (ppo_test.cc compares them).
float ClipCoefficient(float total_norm, double max_norm);

/// One optimiser step from the shards' gradients, with the bits of the library's way
/// (tests/learning/ppo_test.cc compares them):
///   opt.zero_grad(); each .grad = the sum over shards in shard order (a parameter no shard has a
///   gradient for keeps a zeroed .grad if it had one);
///   torch::nn::utils::clip_grad_norm_(params, max_norm); opt.step().
/// `opt` must be a one-group Adam over exactly `params`, with one gradient (or none) per
/// parameter from each shard. Unlike zero_grad, a .grad that is a plain tensor is overwritten
/// in place, not replaced. The parameters are shared out over `threads` in two parallel
/// sections (sum and norms; clip and Adam), each parameter's work its own, so the bits do not
/// depend on `threads`. Where LibTorch runs its AVX2 / AVX-512 kernels, clip and Adam are one
/// pass per parameter (data_parallel.cc says how its elements match those kernels).
/// Returns the total gradient norm before clipping (0 if no parameter has a gradient).
double StepOptimiser(torch::optim::Adam& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<std::vector<torch::Tensor>>& per_shard, double max_norm, int threads = 1);

}  // namespace vp::learning
