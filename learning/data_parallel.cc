#include "learning/data_parallel.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/variable.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

namespace {

// fn(i) for every i in [0, n), split over up to `threads` contiguous ranges, each cut where
// the running total of cost(i) comes closest to its share; each range on a shard thread.
void ForEachSplit(int n, int threads, const std::function<std::int64_t(int)>& cost,
                  const std::function<void(int)>& fn) {
  threads = std::max(1, std::min(threads, n));
  std::vector<int> bounds = {0};
  if (threads > 1) {
    std::vector<std::int64_t> prefix(n + 1, 0);
    for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + cost(i);
    for (int j = 1; j < threads; ++j) {
      const double target = double(prefix[n]) * j / threads;
      int cut = bounds.back() + 1;
      while (cut < n && std::abs(double(prefix[cut + 1]) - target) <= std::abs(double(prefix[cut]) - target)) ++cut;
      if (cut < n) bounds.push_back(cut);  // no empty range
    }
  }
  bounds.push_back(n);
  RunShards(static_cast<int>(bounds.size()) - 1, [&](int k) {
    torch::NoGradGuard no_grad;
    for (int i = bounds[k]; i < bounds[k + 1]; ++i) fn(i);
  });
}

// Adam's step for one parameter in one pass over its four arrays, where LibTorch makes seven
// passes (for a network of this size most of the step's time: 250 us against 33 us for NNO's
// 89 000 parameters on one core). Every element is computed as LibTorch's AVX2 and AVX-512
// kernels compute it (Debian's build; they use FMA), vector body or scalar tail (checked on 4
// million random elements; ParameterStepsTest compares with Adam::step bit for bit):
//   exp_avg.mul_(b1).add_(g, 1 - b1)            -> fma(g, 1 - b1, m * b1)
//   exp_avg_sq.mul_(b2).addcmul_(g, g, 1 - b2)  -> fma((1 - b2) * g, g, v * b2)
//   (exp_avg_sq.sqrt() / s2).add_(eps)          -> sqrt(v) / s2 + eps   (a division, no reciprocal)
//   p.addcdiv_(exp_avg, denom, w)               -> p + (w * m) / denom
struct AdamScalars {
  float b1, a1, b2, a2, s2, eps, w;  // a1 = 1 - b1, a2 = 1 - b2, s2 = sqrt(bias correction 2)
};

// The gradient is first scaled by `clip` (clip_grad_norm_'s grad.mul_(coef): one product per
// element) and written back, as the library leaves it.
#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) void FusedAdam(float* p, float* g, float* m, float* v, std::int64_t n,
                                                    float clip, const AdamScalars& c) {
  const __m256 b1 = _mm256_set1_ps(c.b1), a1 = _mm256_set1_ps(c.a1), b2 = _mm256_set1_ps(c.b2),
               a2 = _mm256_set1_ps(c.a2), s2 = _mm256_set1_ps(c.s2), eps = _mm256_set1_ps(c.eps),
               w = _mm256_set1_ps(c.w), scale = _mm256_set1_ps(clip);
  std::int64_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 gi = _mm256_mul_ps(_mm256_loadu_ps(g + i), scale);
    _mm256_storeu_ps(g + i, gi);
    const __m256 mi = _mm256_fmadd_ps(gi, a1, _mm256_mul_ps(_mm256_loadu_ps(m + i), b1));
    const __m256 vi = _mm256_fmadd_ps(_mm256_mul_ps(a2, gi), gi, _mm256_mul_ps(_mm256_loadu_ps(v + i), b2));
    _mm256_storeu_ps(m + i, mi);
    _mm256_storeu_ps(v + i, vi);
    const __m256 denom = _mm256_add_ps(_mm256_div_ps(_mm256_sqrt_ps(vi), s2), eps);
    _mm256_storeu_ps(p + i, _mm256_add_ps(_mm256_loadu_ps(p + i), _mm256_div_ps(_mm256_mul_ps(w, mi), denom)));
  }
  for (; i < n; ++i) {
    const float gi = g[i] * clip;
    g[i] = gi;
    const float mi = __builtin_fmaf(gi, c.a1, m[i] * c.b1);
    const float vi = __builtin_fmaf(c.a2 * gi, gi, v[i] * c.b2);
    m[i] = mi;
    v[i] = vi;
    p[i] = p[i] + (c.w * mi) / (__builtin_sqrtf(vi) / c.s2 + c.eps);
  }
}

// Only where LibTorch runs those kernels: a CPU with AVX2 and FMA, and no
// ATEN_CPU_CAPABILITY asking for its baseline kernels (which round without FMA). Elsewhere
// LibTorch's own operations are used.
bool FusedAdamRuns() {
  static const bool runs = [] {
    const char* capability = std::getenv("ATEN_CPU_CAPABILITY");
    const bool vector_kernels = !capability || !*capability || std::strcmp(capability, "avx2") == 0 ||
                                std::strcmp(capability, "avx512") == 0;
    return vector_kernels && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return runs;
}
#else
void FusedAdam(float*, float*, float*, float*, std::int64_t, float, const AdamScalars&) {}
bool FusedAdamRuns() { return false; }
#endif

// A dense float CPU tensor whose memory holds its values as they read (no lazy negation, not
// a zero tensor without memory).
bool PlainFloats(const torch::Tensor& t) {
  return t.layout() == torch::kStrided && t.scalar_type() == torch::kFloat32 && t.device().type() == torch::kCPU &&
         t.is_contiguous() && !t.is_neg() && !t._is_zerotensor();
}

// params[i].grad = the sum of the shards' gradients of parameter i, in shard order (as
// grads[0].clone().add_(grads[1])...: one float addition per element and shard); zeroed if no
// shard has one (what zero_grad would have left). The sum is written into .grad's own buffer
// when it fits (a plain tensor outside any graph), else into a new one.
void SumShardGradients(const torch::Tensor& param, const std::vector<std::vector<torch::Tensor>>& per_shard,
                       int i) {
  std::vector<const torch::Tensor*> parts;
  for (const std::vector<torch::Tensor>& grads : per_shard) {
    if (grads[i].defined()) parts.push_back(&grads[i]);
  }
  torch::Tensor handle = param;  // mutable_grad() needs a non-const tensor
  torch::Tensor& grad = handle.mutable_grad();
  if (parts.empty()) {
    if (grad.defined()) grad.zero_();
    return;
  }
  const bool plain = std::all_of(parts.begin(), parts.end(), [&](const torch::Tensor* t) {
    return PlainFloats(*t) && t->sizes() == param.sizes();
  });
  if (!plain) {  // LibTorch's own operations (a gradient can be a view: .grad must not be)
    torch::Tensor sum = parts[0]->clone();
    for (std::size_t s = 1; s < parts.size(); ++s) sum.add_(*parts[s]);
    grad = sum;
    return;
  }
  if (!grad.defined() || !PlainFloats(grad) || grad.sizes() != param.sizes() || grad.requires_grad()) {
    grad = torch::empty_like(*parts[0]);
  }
  torch::autograd::impl::bump_version(grad);  // written in place
  float* out = grad.data_ptr<float>();
  const std::int64_t n = grad.numel();
  const float* first = parts[0]->data_ptr<float>();
  if (parts.size() == 1) {
    std::copy_n(first, n, out);
    return;
  }
  const float* second = parts[1]->data_ptr<float>();
  for (std::int64_t j = 0; j < n; ++j) out[j] = first[j] + second[j];
  for (std::size_t s = 2; s < parts.size(); ++s) {
    const float* in = parts[s]->data_ptr<float>();
    for (std::int64_t j = 0; j < n; ++j) out[j] += in[j];
  }
}

// Adam's step for parameter p (whose gradient is first multiplied by clip), LibTorch's
// operations in the order Adam::step runs them, or the fused pass where it gives their bits.
void AdamParameterStep(torch::Tensor p, torch::optim::AdamParamState* st, const torch::optim::AdamOptions& options,
                       float clip) {
  torch::Tensor& grad = p.mutable_grad();
  torch::Tensor& m = st->exp_avg();
  torch::Tensor& v = st->exp_avg_sq();
  st->step(st->step() + 1);
  const double lr = options.lr(), eps = options.eps();
  const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
  const double bias_correction1 = 1 - std::pow(beta1, st->step());
  const double bias_correction2 = 1 - std::pow(beta2, st->step());
  const auto fits = [&](const torch::Tensor& t) { return PlainFloats(t) && t.sizes() == p.sizes(); };
  if (FusedAdamRuns() && fits(p) && fits(grad) && fits(m) && fits(v)) {
    // The scalars as LibTorch converts them for a float tensor.
    const AdamScalars c{float(beta1), float(1 - beta1), float(beta2), float(1 - beta2),
                        float(std::sqrt(bias_correction2)), float(eps), float(-lr / bias_correction1)};
    FusedAdam(p.data_ptr<float>(), grad.data_ptr<float>(), m.data_ptr<float>(), v.data_ptr<float>(), p.numel(),
              clip, c);
    // Written in place as the kernels would: autograd's check of saved tensors sees it.
    for (const torch::Tensor* t : {&p, &grad, &m, &v}) torch::autograd::impl::bump_version(*t);
    return;
  }
  grad.mul_(clip);  // a float scalar: the float product mul_ by clip_grad_norm_'s 0-dim tensor makes
  m.mul_(beta1).add_(grad, 1 - beta1);
  v.mul_(beta2).addcmul_(grad, grad, 1 - beta2);
  const torch::Tensor denom = (v.sqrt() / std::sqrt(bias_correction2)).add_(eps);
  p.addcdiv_(m, denom, -lr / bias_correction1);
}

}  // namespace

float ClipCoefficient(float total_norm, double max_norm) {
  // `max_norm / t` is empty_like(t).fill_(max_norm).div_(t) (TensorOperators.h); `t + 1e-6` and
  // clamp's bound take the float of their scalar; clamp keeps a NaN.
  const float clip = static_cast<float>(max_norm) / (total_norm + static_cast<float>(1e-6));
  return std::isnan(clip) ? clip : std::min(clip, 1.0f);
}

double StepOptimiser(torch::optim::Adam& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<std::vector<torch::Tensor>>& per_shard, double max_norm, int threads) {
  torch::NoGradGuard no_grad;
  const int n = static_cast<int>(params.size());
  if (opt.param_groups().size() != 1 || opt.param_groups()[0].params().size() != params.size() ||
      !std::equal(params.begin(), params.end(), opt.param_groups()[0].params().begin(),
                  [](const torch::Tensor& a, const torch::Tensor& b) { return a.is_same(b); })) {
    throw std::logic_error("StepOptimiser: the optimiser's parameters are not `params`");
  }
  for (const std::vector<torch::Tensor>& grads : per_shard) {
    if (grads.size() != params.size()) throw std::logic_error("StepOptimiser: a shard's gradients are not one per parameter");
  }
  auto& group = opt.param_groups()[0];
  const auto& options = static_cast<const torch::optim::AdamOptions&>(group.options());
  // Not the trainer's Adam (a restored checkpoint may ask for it): the library's step.
  const bool library_step = options.weight_decay() != 0.0 || options.amsgrad();
  // States are created here, before the threads: the optimiser's map is not thread-safe.
  std::vector<torch::optim::AdamParamState*> states(n, nullptr);
  for (int i = 0; i < n && !library_step; ++i) {
    const bool has_grad = params[i].grad().defined() ||
                          std::any_of(per_shard.begin(), per_shard.end(),
                                      [&](const std::vector<torch::Tensor>& g) { return g[i].defined(); });
    if (!has_grad) continue;
    auto& slot = opt.state()[c10::guts::to_string(params[i].unsafeGetTensorImpl())];
    if (!slot) {
      auto st = std::make_unique<torch::optim::AdamParamState>();
      st->step(0);
      st->exp_avg(torch::zeros_like(params[i], torch::MemoryFormat::Preserve));
      st->exp_avg_sq(torch::zeros_like(params[i], torch::MemoryFormat::Preserve));
      slot = std::move(st);
    }
    states[i] = static_cast<torch::optim::AdamParamState*>(slot.get());
  }
  auto cost = [&](int i) { return params[i].numel(); };
  // Section 1: the sums and each parameter's norm.
  std::vector<torch::Tensor> norms(n);
  ForEachSplit(n, threads, cost, [&](int i) {
    SumShardGradients(params[i], per_shard, i);
    if (params[i].grad().defined()) norms[i] = params[i].grad().norm(2.0);
  });
  // clip_grad_norm_'s total norm, the norm of its stacked norms over the parameters with a
  // gradient: copied into one tensor, as stack makes it (~1 us against ~8 for stack's 13 views).
  std::vector<float> with_grad;
  for (const torch::Tensor& norm : norms) {
    if (norm.defined()) with_grad.push_back(*norm.data_ptr<float>());
  }
  if (with_grad.empty()) return 0.0;
  const float total = with_grad.size() == 1 ? with_grad[0] : *torch::tensor(with_grad).norm(2.0).data_ptr<float>();
  const float clip = ClipCoefficient(total, max_norm);
  // Section 2: each parameter's clipped gradient and Adam step.
  ForEachSplit(n, threads, cost, [&](int i) {
    if (!params[i].grad().defined()) return;
    if (library_step) {
      params[i].grad().mul_(clip);
    } else {
      AdamParameterStep(params[i], states[i], options, clip);
    }
  });
  if (library_step) opt.step();
  return total;
}

}  // namespace vp::learning
