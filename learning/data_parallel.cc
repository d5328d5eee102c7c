#include "learning/data_parallel.h"

#include <exception>
#include <thread>

namespace vp::learning {

ShardPlan::ShardPlan(std::int64_t n, int shards)
    : n_(n), shards_(static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(shards, n)))) {}

std::int64_t ShardPlan::begin(int k) const {
  const std::int64_t base = n_ / shards_, extra = n_ % shards_;
  return k * base + std::min<std::int64_t>(k, extra);
}

void RunShards(int shards, const std::function<void(int k)>& fn) {
  if (shards <= 1) {
    fn(0);
    return;
  }
  std::vector<std::exception_ptr> errors(shards);
  // Thread-local state to carry over: gradient mode, and OpenMP's thread count (an ICV of the
  // calling thread: a new thread would start from one per core and fight its sibling shard).
  const bool grad_mode = torch::GradMode::is_enabled();
  const int intra_op_threads = torch::get_num_threads();
  std::vector<std::thread> threads;
  threads.reserve(shards - 1);
  for (int k = 1; k < shards; ++k) {
    threads.emplace_back([&, k] {
      try {
        torch::AutoGradMode mode(grad_mode);
        torch::set_num_threads(intra_op_threads);
        fn(k);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    });
  }
  try {
    fn(0);
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

std::vector<torch::Tensor> Gradients(const torch::Tensor& loss, const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> grads = torch::autograd::grad({loss}, params, /*grad_outputs=*/{},
                                                           /*retain_graph=*/false,
                                                           /*create_graph=*/false,
                                                           /*allow_unused=*/true);
  return grads;
}

void SetSummedGradients(const std::vector<torch::Tensor>& params,
                        const std::vector<std::vector<torch::Tensor>>& per_shard) {
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < params.size(); ++i) {
    torch::Tensor sum;
    for (const std::vector<torch::Tensor>& grads : per_shard) {
      if (!grads[i].defined()) continue;
      if (sum.defined()) {
        sum.add_(grads[i]);
      } else {
        sum = grads[i].clone();  // own storage: a gradient can be a view, .grad must not be
      }
    }
    if (!sum.defined()) continue;  // unused by every shard: .grad stays as the caller left it
    torch::Tensor param = params[i];  // a handle: mutable_grad() needs a non-const tensor
    param.mutable_grad() = sum;
  }
}

}  // namespace vp::learning
