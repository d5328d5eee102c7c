#pragma once
/// The pieces of PPO-GAE that tests check by hand (internal to learning/; includes torch).

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace vp::learning {

/// GAE (paper eq. 6) over every agent's sample chain: `next[j]` is the agent's following
/// sample (-1 at the end of the chain), `done[j]` marks the sample whose step ended the
/// agent's mission. Training plays episodes to completion, so chains end terminal and no
/// bootstrap value is needed. Samples must be in time order (next[j] > j).
void ComputeGae(const std::vector<float>& reward, const std::vector<float>& value,
                const std::vector<std::uint8_t>& done, const std::vector<int>& next, double gamma,
                double lambda, std::vector<float>* advantage, std::vector<float>* returns);

/// PPO clipped surrogate (paper eq. 7), value loss (eq. 8) and entropy bonus (eq. 9) combined
/// into the loss to minimise: policy + value_coef * value - entropy_coef * entropy.
struct PpoLoss {
  torch::Tensor total, policy, value, entropy, approx_kl, clip_fraction;
};
PpoLoss ComputePpoLoss(const torch::Tensor& logp, const torch::Tensor& logp_old,
                       const torch::Tensor& advantage, const torch::Tensor& value,
                       const torch::Tensor& returns, const torch::Tensor& log_std, double clip,
                       double value_coef, double entropy_coef);

}  // namespace vp::learning
