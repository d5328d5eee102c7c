#pragma once
/// PPO-GAE: advantages (GAE), the clipped loss, reward scaling and the minibatch update over a
/// rollout (internal to learning/; includes torch).

#include "base/moments.h"
#include "base/rng.h"
#include "learning/data_parallel.h"
#include "learning/policy_net.h"
#include "learning/rollout.h"

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace vp::learning {

/// GAE (paper eq. 6) over every agent's sample chain: `next[j]` is the agent's following
/// sample (-1 at the end of the chain), `done[j]` marks the sample whose step ended the
/// agent's mission. A chain that ends without `done` was cut by the episode's horizon: its
/// last step is bootstrapped with `bootstrap[j]`, the value of the state after it (the
/// observation carries no clock, so the horizon is not part of the state the value sees;
/// null `bootstrap`: 0). Samples must be in time order (next[j] > j).
void ComputeGae(const std::vector<float>& reward, const std::vector<float>& value,
                const std::vector<std::uint8_t>& done, const std::vector<int>& next, double gamma,
                double lambda, std::vector<float>* advantage, std::vector<float>* returns,
                const std::vector<float>* bootstrap = nullptr);

/// PPO clipped surrogate (paper eq. 7), value loss (eq. 8) and entropy bonus (eq. 9) combined
/// into the loss to minimise: policy + value_coef * value - entropy_coef * entropy.
/// With value_clip > 0 the value loss is the larger of the plain and the clipped squared
/// error, the new value kept within value_clip of `value_old` (CleanRL, SB3's clip_range_vf).
/// approx_kl is the unbiased, non-negative estimator mean((r - 1) - log r) of KL(old || new).
struct PpoLoss {
  torch::Tensor total, policy, value, entropy, approx_kl, clip_fraction;
};
PpoLoss ComputePpoLoss(const torch::Tensor& logp, const torch::Tensor& logp_old,
                       const torch::Tensor& advantage, const torch::Tensor& value,
                       const torch::Tensor& returns, const torch::Tensor& log_std, double clip,
                       double value_coef, double entropy_coef,
                       const torch::Tensor& value_old = {}, double value_clip = 0.0);

/// The return statistics reward scaling starts from (SB3's VecNormalize: a variance of 1 over
/// a token count, so the first rollout's spread dominates at once).
constexpr io::Moments kInitialReturnMoments{0.0, 1.0, 1e-4};

/// Divides every reward by the running standard deviation of the discounted return each agent
/// has collected so far in its episode (updated with this rollout first), then clips to
/// +-clip. The rollout must hold whole episodes (chains start at an episode's first step).
void ScaleRewardsByReturnSpread(double gamma, double clip, io::Moments* moments, Rollout* r);

/// The knobs of one PPO update.
struct PpoSettings {
  int epochs = 4;
  int minibatch = 64;
  double clip = 0.2, value_coef = 0.5, entropy_coef = 0.01;
  double value_clip = 0.0;     ///< 0: plain value loss
  double max_grad_norm = 0.5;  ///< global norm over the parameters being stepped
  /// Stop the update after an epoch whose mean approx KL exceeds this, and within an epoch as
  /// soon as one minibatch's exceeds 1.5x it (SB3's rule); 0: never stop early.
  double target_kl = 0.0;
  double log_std_min = -20.0, log_std_max = 2.0;  ///< bounds kept after every step
  bool critic_only = false;    ///< move only the value head (critic warm-up)
  /// Each minibatch is split into this many shards whose gradients are computed side by side,
  /// one thread each (learning/data_parallel.h); 1: the whole minibatch on the calling thread.
  int shards = 1;
};

struct PpoStats {
  int epochs_run = 0;          ///< epochs begun (the last may have stopped early)
  int minibatches = 0;         ///< gradient steps taken
  bool stopped_early = false;  ///< the KL rule ended the update
  bool diverged = false;       ///< a non-finite loss: no step was taken with it
  double approx_kl = 0.0;      ///< mean over the update's minibatches
  double clip_fraction = 0.0;  ///< mean over the update's minibatches
  double value_loss = 0.0;     ///< of the last minibatch
};

/// PPO epochs over shuffled minibatches of `r` (advantage and returns filled in), advantages
/// normalised per minibatch. `opt` steps every parameter, `critic_opt` the value head alone.
PpoStats PpoUpdate(PolicyNet& net, ShardedAdam& opt, ShardedAdam& critic_opt,
                   const Rollout& r, const PpoSettings& s, core::Rng* rng,
                   PhaseTimes* times = nullptr);

/// 1 - Var(returns - values) / Var(returns): how much of the returns the critic explains
/// (1 perfect, 0 no better than a constant, negative worse).
double ExplainedVariance(const std::vector<float>& value, const std::vector<float>& returns);

}  // namespace vp::learning
