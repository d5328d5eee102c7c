#include "learning/ppo.h"

#include "learning/data_parallel.h"
#include "learning/policy_inference.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace vp::learning {

using Clock = PhaseClock;

void ComputeGae(const std::vector<float>& reward, const std::vector<float>& value,
                const std::vector<std::uint8_t>& done, const std::vector<int>& next, double gamma,
                double lambda, std::vector<float>* advantage, std::vector<float>* returns,
                const std::vector<float>* bootstrap) {
  const std::size_t n = reward.size();
  advantage->assign(n, 0.0f);
  returns->assign(n, 0.0f);
  // Samples are in time order, so a sample's successor always has a larger index.
  for (std::size_t j = n; j-- > 0;) {
    const bool chain_end = done[j] || next[j] < 0;
    const double cut_value = !done[j] && bootstrap ? (*bootstrap)[j] : 0.0;
    const double next_value = chain_end ? cut_value : value[next[j]];
    const double next_adv = chain_end ? 0.0 : (*advantage)[next[j]];
    const double delta = reward[j] + gamma * next_value - value[j];
    (*advantage)[j] = static_cast<float>(delta + gamma * lambda * next_adv);
    (*returns)[j] = (*advantage)[j] + value[j];
  }
}

PpoLoss ComputePpoLoss(const torch::Tensor& logp, const torch::Tensor& logp_old,
                       const torch::Tensor& advantage, const torch::Tensor& value,
                       const torch::Tensor& returns, const torch::Tensor& log_std, double clip,
                       double value_coef, double entropy_coef, const torch::Tensor& value_old,
                       double value_clip) {
  PpoLoss out;
  const torch::Tensor log_ratio = logp - logp_old;
  const torch::Tensor ratio = torch::exp(log_ratio);
  const torch::Tensor surr1 = ratio * advantage;
  const torch::Tensor surr2 = torch::clamp(ratio, 1.0 - clip, 1.0 + clip) * advantage;
  out.policy = -torch::min(surr1, surr2).mean();
  const torch::Tensor plain = (value - returns).pow(2);
  if (value_clip > 0.0 && value_old.defined()) {
    const torch::Tensor clipped = value_old + torch::clamp(value - value_old, -value_clip, value_clip);
    out.value = torch::max(plain, (clipped - returns).pow(2)).mean();
  } else {
    out.value = plain.mean();
  }
  out.entropy = (log_std + 0.5 * std::log(2.0 * M_PI * M_E)).sum();
  out.total = out.policy + value_coef * out.value - entropy_coef * out.entropy;
  {
    torch::NoGradGuard no_grad;
    out.approx_kl = ((ratio - 1.0) - log_ratio).mean();
    out.clip_fraction = ((ratio - 1.0).abs() > clip).to(torch::kFloat32).mean();
  }
  return out;
}

void ScaleRewardsByReturnSpread(double gamma, double clip, io::Moments* moments, Rollout* r) {
  const std::size_t n = r->reward.size();
  std::vector<double> ret(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {  // time order: a sample's successor comes later
    ret[j] += r->reward[j];
    if (r->next[j] >= 0) ret[r->next[j]] = gamma * ret[j];
  }
  *moments = io::MergeMoments(*moments, io::BatchMoments(ret));
  const double scale = 1.0 / std::sqrt(moments->var + 1e-8);
  for (float& x : r->reward) {
    x = static_cast<float>(std::clamp(x * scale, -clip, clip));
  }
}

double ExplainedVariance(const std::vector<float>& value, const std::vector<float>& returns) {
  const std::size_t n = returns.size();
  if (n < 2) return 0.0;
  double mr = 0.0, md = 0.0;
  for (std::size_t j = 0; j < n; ++j) mr += returns[j], md += returns[j] - value[j];
  mr /= n, md /= n;
  double vr = 0.0, vd = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    vr += (returns[j] - mr) * (returns[j] - mr);
    const double d = returns[j] - value[j] - md;
    vd += d * d;
  }
  return vr > 0.0 ? 1.0 - vd / vr : 0.0;
}

PpoStats PpoUpdate(PolicyNet& net, ShardedAdam& opt, ShardedAdam& critic_opt,
                   const Rollout& r, const PpoSettings& s, core::Rng* rng, PhaseTimes* times) {
  PhaseTimes unused;
  if (!times) times = &unused;
  if (s.minibatch < 1) throw std::invalid_argument("PpoUpdate: minibatch must be >= 1");
  PpoStats stats;
  const int n = static_cast<int>(r.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  double kl_sum = 0.0, clip_sum = 0.0;
  const std::vector<torch::Tensor>& all_params = opt.params();
  const std::vector<torch::Tensor>& critic_params = critic_opt.params();
  const PolicyInputBuilder input_builder(net);  // the statistics do not move during an update
  std::vector<PolicyInputs> inputs(std::max(s.shards, 1));
  // Each shard's gradients live until that shard's next minibatch, which frees them on the
  // thread that made them (freed on the caller, they cost it ~1 us each in cache misses).
  std::vector<std::vector<torch::Tensor>> grads;
  // The samples' actions, old log-probabilities, advantages (normalised per minibatch), returns
  // and old values in this epoch's order: each minibatch is a contiguous slice of them. They
  // are gathered for the whole epoch at once, its minibatches shared out over the shard threads
  // (each normalisation is a few LibTorch operations, ~20 us; serial, the other core waited).
  std::vector<float> u(3 * n), lp(n), adv(n), ret(n), v_old(n);
  const int minibatches = (n + s.minibatch - 1) / s.minibatch;
  const int gatherers = std::max(1, std::min(s.shards, minibatches));
  for (int epoch = 0; epoch < s.epochs && !stats.diverged && !stats.stopped_early; ++epoch) {
    ++stats.epochs_run;
    rng->Shuffle(order.begin(), order.end());
    auto t = Clock::now();
    RunShards(gatherers, [&](int k) {
      for (int j = k; j < minibatches; j += gatherers) {
        const int lo = j * s.minibatch, hi = std::min(n, lo + s.minibatch);
        for (int i = lo; i < hi; ++i) {
          const int row = order[i];
          std::copy_n(&r.actions[3 * row], 3, &u[3 * i]);
          lp[i] = r.logp[row];
          adv[i] = r.advantage[row];
          ret[i] = r.returns[row];
          v_old[i] = r.value[row];
        }
        if (hi - lo > 1) {
          torch::Tensor a = torch::from_blob(adv.data() + lo, {hi - lo});
          const torch::Tensor normalised = ((a - a.mean()) / (a.std() + 1e-8)).contiguous();
          std::copy_n(normalised.data_ptr<float>(), hi - lo, adv.data() + lo);
        }
      }
    });
    times->forward += Seconds(t, &t);
    double epoch_kl = 0.0;
    int epoch_steps = 0;
    for (int lo = 0; lo < n; lo += s.minibatch) {
      t = Clock::now();
      const int hi = std::min(n, lo + s.minibatch);
      const auto m = static_cast<std::int64_t>(hi - lo);
      const torch::Tensor adv_t = torch::from_blob(adv.data() + lo, {m});
      // Each shard's loss is its share of the minibatch mean, so the summed gradients are the
      // minibatch's; the entropy term (parameters only) is counted once, in shard 0.
      const ShardPlan plan(m, s.shards);
      const std::vector<torch::Tensor>& params = s.critic_only ? critic_params : all_params;
      // Each shard's statistics as numbers: a loss tensor would keep its graph, and with it
      // views of the shard's input buffers, past the minibatch.
      struct ShardStats {
        double approx_kl = 0.0, clip_fraction = 0.0, value_loss = 0.0;
      };
      std::vector<ShardStats> shard_stats(plan.count());
      grads.resize(plan.count());  // fewer only for a minibatch of fewer rows than shards
      double shard0_forward = 0.0, shard0_backward = 0.0;
      RunShards(plan.count(), [&](int k) {
        auto tk = Clock::now();
        grads[k].clear();
        const std::int64_t b = plan.begin(k), e = plan.end(k);
        input_builder.Build(r.obs, std::vector<int>(order.begin() + lo + b, order.begin() + lo + e), &inputs[k]);
        auto [mean, value] = net->Forward(inputs[k]);
        const torch::Tensor logp =
            GaussianLogProb(torch::from_blob(u.data() + 3 * (lo + b), {e - b, 3}), mean, net->log_std);
        const PpoLoss loss = ComputePpoLoss(
            logp, torch::from_blob(lp.data() + lo + b, {e - b}), adv_t.slice(0, b, e), value,
            torch::from_blob(ret.data() + lo + b, {e - b}), net->log_std, s.clip, s.value_coef, s.entropy_coef,
            torch::from_blob(v_old.data() + lo + b, {e - b}), s.value_clip);
        torch::Tensor objective;
        if (plan.count() == 1) {
          objective = s.critic_only ? loss.value : loss.total;
        } else {
          const double share = double(e - b) / double(m);
          objective = s.critic_only ? share * loss.value : share * (loss.policy + s.value_coef * loss.value);
          if (k == 0 && !s.critic_only) objective = objective - s.entropy_coef * loss.entropy;
        }
        shard_stats[k] = {loss.approx_kl.item<double>(), loss.clip_fraction.item<double>(),
                          loss.value.item<double>()};
        if (k == 0) shard0_forward = Seconds(tk, &tk);
        if (!torch::isfinite(loss.total).item<bool>()) return;  // no gradients from it
        grads[k] = Gradients(objective, params);
        if (k == 0) shard0_backward = Seconds(tk, &tk);
      });
      const bool finite = std::all_of(grads.begin(), grads.end(),
                                      [](const std::vector<torch::Tensor>& g) { return !g.empty(); });
      if (!finite) {
        stats.diverged = true;
        break;
      }
      // Shard 0's split of its own time between forward and backward stands for the whole
      // parallel section's.
      const double parallel = Seconds(t, &t);
      const double shard0 = shard0_forward + shard0_backward;
      times->forward += shard0 > 0.0 ? parallel * shard0_forward / shard0 : 0.0;
      times->backward += shard0 > 0.0 ? parallel * shard0_backward / shard0 : parallel;
      // In the critic's warm-up only the value head moves, with its own optimiser: the shared
      // encoder and the actor stay as they are.
      (s.critic_only ? critic_opt : opt).Step(grads, s.max_grad_norm);
      if (!s.critic_only) {
        torch::NoGradGuard no_grad;
        net->log_std.clamp_(s.log_std_min, s.log_std_max);
      }
      times->optimise += Seconds(t, &t);
      ++stats.minibatches;
      double kl = 0.0, clip_fraction = 0.0, value_loss = 0.0;
      for (int k = 0; k < plan.count(); ++k) {
        const double share = double(plan.size(k)) / double(m);
        kl += share * shard_stats[k].approx_kl;
        clip_fraction += share * shard_stats[k].clip_fraction;
        value_loss += share * shard_stats[k].value_loss;
      }
      kl_sum += kl;
      clip_sum += clip_fraction;
      epoch_kl += kl;
      ++epoch_steps;
      stats.value_loss = value_loss;
      if (s.target_kl > 0.0 && !s.critic_only && kl > 1.5 * s.target_kl) {
        stats.stopped_early = true;
        break;
      }
    }
    if (s.target_kl > 0.0 && !s.critic_only && epoch_steps > 0 && epoch_kl / epoch_steps > s.target_kl) {
      stats.stopped_early = true;
    }
  }
  if (stats.minibatches > 0) {
    stats.approx_kl = kl_sum / stats.minibatches;
    stats.clip_fraction = clip_sum / stats.minibatches;
  }
  return stats;
}

}  // namespace vp::learning
