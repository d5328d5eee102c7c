#include "learning/data_parallel.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>

namespace vp::learning {

ShardPlan::ShardPlan(std::int64_t n, int shards)
    : n_(n), shards_(static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(shards, n)))) {}

std::int64_t ShardPlan::begin(int k) const {
  const std::int64_t base = n_ / shards_, extra = n_ % shards_;
  return k * base + std::min<std::int64_t>(k, extra);
}

namespace {

// Thread-local state a shard takes over from its caller: the gradient mode.
struct CallerState {
  bool grad_mode = torch::GradMode::is_enabled();
};

void RunAs(const CallerState& caller, const std::function<void(int k)>& fn, int k,
           std::exception_ptr* error) {
  try {
    torch::AutoGradMode mode(caller.grad_mode);
    fn(k);
  } catch (...) {
    *error = std::current_exception();
  }
}

void Pause() {
#if defined(__x86_64__)
  __builtin_ia32_pause();
#endif
}

// Shard threads kept between calls: a minibatch runs several short parallel sections, and
// starting a thread for each cost more than some of them. It also keeps LibTorch's per-thread
// start-up out of the sections: a thread's first parallel operation sets the intra-op thread
// count again, process-wide (at::init_num_threads), and done beside a running shard that
// corrupted the heap now and then (training with 2 threads aborted in cloning in 3 of 6 runs).
// Workers are started one at a time while no shard runs, and wait for the next section
// spinning briefly, then asleep; so does the caller for its section's other shards. One caller at a time: a call that finds the pool busy (from
// another thread, or nested) runs its shards one after the other itself, with the same result.
class ShardPool {
 public:
  static ShardPool& Get() {
    static ShardPool* pool = new ShardPool;  // never destroyed: workers may still wait at exit
    return *pool;
  }

  bool TryRun(int shards, const std::function<void(int k)>& fn, std::vector<std::exception_ptr>* errors) {
    std::unique_lock<std::mutex> busy(busy_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    while (static_cast<int>(workers_.size()) < shards - 1) {
      const int k = static_cast<int>(workers_.size()) + 1;
      workers_.emplace_back([this, k] {
        // LibTorch's per-thread initialisation, which its first parallel_for would do (the
        // flag is one per thread, shared with libtorch: a GNU-unique symbol).
        at::internal::lazy_init_num_threads();
        started_.fetch_add(1);
        Work(k);
      });
      workers_.back().detach();
      while (started_.load() < k) std::this_thread::yield();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      errors_ = errors;
      caller_ = CallerState();
      shards_ = shards;
      pending_.store(shards - 1);
      generation_.fetch_add(1);
    }
    wake_.notify_all();
    RunAs(caller_, fn, 0, &(*errors)[0]);
    for (int spin = 0; spin < 20000 && pending_.load() > 0; ++spin) Pause();
    if (pending_.load() > 0) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [&] { return pending_.load() == 0; });
    }
    return true;
  }

 private:
  void Work(int k) {
    std::uint64_t seen = 0;
    for (;;) {
      // Spin a little (the next section usually follows within microseconds), then sleep.
      for (int spin = 0; spin < 20000 && generation_.load() == seen; ++spin) Pause();
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_.load() != seen; });
      // The latest section, read whole: one this worker slept through needed no shard of it
      // (every section waits for its own shards before the next begins).
      seen = generation_.load();
      const int shards = shards_;
      const std::function<void(int k)>* fn = fn_;
      std::exception_ptr* error = k < shards ? &(*errors_)[k] : nullptr;
      const CallerState caller = caller_;
      lock.unlock();
      if (k < shards) {
        RunAs(caller, *fn, k, error);
        if (pending_.fetch_sub(1) == 1) {
          std::lock_guard<std::mutex> done(mutex_);  // the caller may be about to wait
          done_.notify_one();
        }
      }
    }
  }

  std::mutex busy_;   // held by the one call in flight
  std::mutex mutex_;  // guards the section's fields below and the sleepers' wait
  std::condition_variable wake_;  // a new section
  std::condition_variable done_;  // the section's last worker shard finished
  std::vector<std::thread> workers_;  // worker k runs shard k
  const std::function<void(int k)>* fn_ = nullptr;
  std::vector<std::exception_ptr>* errors_ = nullptr;
  CallerState caller_;
  int shards_ = 0;
  std::atomic<int> started_{0};  // workers past their initialisation
  std::atomic<int> pending_{0};
  std::atomic<std::uint64_t> generation_{0};
};

}  // namespace

void RunShards(int shards, const std::function<void(int k)>& fn) {
  if (shards <= 1) {
    fn(0);
    return;
  }
  std::vector<std::exception_ptr> errors(shards);
  // A shard's own RunShards (nested: the pool is this call's) runs serially, as does a call
  // that finds the pool busy with another thread's.
  thread_local bool in_shard = false;
  struct Section {
    bool outer = in_shard;
    Section() { in_shard = true; }
    ~Section() { in_shard = outer; }
  } section;
  if (section.outer || !ShardPool::Get().TryRun(shards, fn, &errors)) {
    const CallerState caller;
    for (int k = 0; k < shards; ++k) RunAs(caller, fn, k, &errors[k]);
  }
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

ShardedAdam::ShardedAdam(const std::vector<torch::Tensor>& params, const torch::optim::AdamOptions& options,
                         int parts)
    : params_(params) {
  std::int64_t total = 0;
  for (const torch::Tensor& p : params_) total += p.numel();
  const int n = static_cast<int>(params_.size());
  parts = std::max(1, std::min(parts, n));
  // Cut where the running element count passes each group's share.
  begin_ = {0};
  std::int64_t running = 0;
  for (int i = 0; i < n && static_cast<int>(begin_.size()) < parts; ++i) {
    running += params_[i].numel();
    if (running * parts >= total * static_cast<std::int64_t>(begin_.size()) && i + 1 < n) begin_.push_back(i + 1);
  }
  begin_.push_back(n);
  for (std::size_t g = 0; g + 1 < begin_.size(); ++g) {
    groups_.push_back(std::make_unique<torch::optim::Adam>(
        std::vector<torch::Tensor>(params_.begin() + begin_[g], params_.begin() + begin_[g + 1]), options));
  }
}

int ShardedAdam::group_of(std::size_t i) const {
  return static_cast<int>(std::upper_bound(begin_.begin(), begin_.end(), static_cast<int>(i)) - begin_.begin()) - 1;
}

double ShardedAdam::Step(const std::vector<std::vector<torch::Tensor>>& per_shard, double max_norm) {
  torch::NoGradGuard no_grad;
  for (const std::vector<torch::Tensor>& grads : per_shard) {
    if (grads.size() != params_.size()) throw std::logic_error("ShardedAdam: a shard's gradients are not one per parameter");
  }
  const int groups = static_cast<int>(groups_.size());
  // Each group: its parameters' summed gradients and their norms.
  std::vector<torch::Tensor> norms(params_.size());
  RunShards(groups, [&](int g) {
    for (int i = begin_[g]; i < begin_[g + 1]; ++i) {
      // The sum accumulates into the first shard's gradient (a tensor of the caller's that no
      // one reads after the step), as grads[0].clone().add_(grads[1])... would, its layout kept.
      torch::Tensor sum;
      for (const std::vector<torch::Tensor>& grads : per_shard) {
        if (!grads[i].defined()) continue;
        if (sum.defined()) {
          sum.add_(grads[i]);
        } else {
          sum = grads[i];
        }
      }
      torch::Tensor p = params_[i];  // mutable_grad() needs a non-const tensor
      if (sum.defined()) {
        p.mutable_grad() = sum;
        norms[i] = sum.norm(2.0);
      } else if (p.grad().defined()) {
        // clip_grad_norm_ counts every parameter whose .grad is defined, zeros included.
        norms[i] = p.mutable_grad().zero_().norm(2.0);
      }
    }
  });
  // clip_grad_norm_: the norm of the parameters' norms, clamp(max_norm / (total + 1e-6), max 1).
  std::vector<torch::Tensor> with_grad;
  for (const torch::Tensor& n : norms) {
    if (n.defined()) with_grad.push_back(n);
  }
  if (with_grad.empty()) return 0.0;
  const torch::Tensor total = torch::stack(with_grad).norm(2.0);
  const torch::Tensor clip = torch::clamp(max_norm / (total + 1e-6), c10::nullopt, 1.0);
  RunShards(groups, [&](int g) {
    for (int i = begin_[g]; i < begin_[g + 1]; ++i) {
      if (norms[i].defined()) params_[i].grad().mul_(clip);
    }
    groups_[g]->step();
  });
  return total.item<double>();
}

void ShardedAdam::SetLearningRate(double lr) {
  for (auto& g : groups_) {
    for (auto& group : g->param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
}

const torch::optim::AdamOptions& ShardedAdam::options() const {
  return static_cast<const torch::optim::AdamOptions&>(groups_.front()->param_groups()[0].options());
}

void ShardedAdam::SetOptions(const torch::optim::AdamOptions& options) {
  for (auto& g : groups_) static_cast<torch::optim::AdamOptions&>(g->param_groups()[0].options()) = options;
}

const torch::optim::AdamParamState* ShardedAdam::StateOf(std::size_t i) const {
  const torch::optim::Adam& opt = *groups_[group_of(i)];
  const auto it = opt.state().find(c10::guts::to_string(params_[i].unsafeGetTensorImpl()));
  return it == opt.state().end() ? nullptr : static_cast<const torch::optim::AdamParamState*>(it->second.get());
}

void ShardedAdam::SetStates(std::vector<std::unique_ptr<torch::optim::AdamParamState>> states) {
  if (states.size() != params_.size()) throw std::logic_error("ShardedAdam: one state per parameter");
  for (auto& g : groups_) g->state().clear();
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (states[i]) groups_[group_of(i)]->state()[c10::guts::to_string(params_[i].unsafeGetTensorImpl())] = std::move(states[i]);
  }
}

}  // namespace vp::learning
