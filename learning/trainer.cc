#include "learning/trainer.h"

#include "base/atomic_file.h"
#include "base/format.h"
#include "base/manifested_directory.h"
#include "core/metrics.h"
#include "core/observation.h"
#include "base/rng.h"
#include "core/simulator.h"
#include "core/vector_env.h"
#include "learning/behaviour_cloning.h"
#include "learning/cpu_allocator.h"
#include "learning/data_parallel.h"
#include "learning/policy_file.h"
#include "learning/policy_inference.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iostream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <unistd.h>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Seconds since *t; moves *t to now (consecutive phases share one clock reading).
double Seconds(Clock::time_point since, Clock::time_point* t) {
  *t = Clock::now();
  return std::chrono::duration<double>(*t - since).count();
}

/// One row of learning_curve.csv: one PPO iteration.
struct CurveRow {
  std::int64_t env_steps = 0, agent_steps = 0;
  double mean_episode_reward = 0.0;  ///< summed over the episode's UAVs, the scenario's reward
  double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;  ///< of the rollout's missions
  double start_radius = 0.0;  ///< m, the rollout's curriculum radius (0: the scenario's missions)
  double approx_kl = 0.0, clip_fraction = 0.0;  ///< means over the update's minibatches
  double explained_variance = 0.0;   ///< of the critic on the rollout, before the update
  double entropy = 0.0;              ///< of the Gaussian policy, nats
  double learning_rate = 0.0;
  int epochs = 0;                    ///< PPO epochs run (fewer than configured: KL stop)
  double wall_time_s = 0.0;          ///< since the start of training, warm start included
};
constexpr int kCurveFields = 14;

NetConfig MakeNetConfig(const TrainConfig& c) {
  NetConfig n;
  n.encoder = c.algo == "nno" ? EncoderKind::kNno : EncoderKind::kDeepSet;
  n.pooling = c.pooling == "sum" ? Pooling::kSum : c.pooling == "max" ? Pooling::kMax : Pooling::kMean;
  n.nno_k = c.nno_k;
  n.sensing_range = c.sensing_range;
  n.hidden1 = c.hidden1;
  n.hidden2 = c.hidden2;
  n.embedding = c.embedding;
  n.init_log_std = c.init_log_std;
  n.canonical_frame = c.canonical_frame;
  n.nno_presence = c.nno_presence;
  return n;
}

void Project(float* a, double a_max) {
  const double n = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
  if (n > a_max) {
    const float s = static_cast<float>(a_max / n);
    a[0] *= s, a[1] *= s, a[2] *= s;
  }
}

// The net's means (rows x 3) and values on `rows` of `obs` (a whole rollout's, re-evaluated),
// split into up to `shards` parts run side by side, each with its own PolicyInference (bit for
// bit the net's forward on that part), and concatenated in row order. Below kMinRowsPerShard
// rows a part costs more than it saves.
constexpr std::int64_t kMinRowsPerShard = 128;

void ShardedInference(std::vector<PolicyInference>& policies, const core::Observation& obs,
                      const std::vector<int>& rows, std::vector<float>* mean, std::vector<float>* value) {
  const auto n = static_cast<std::int64_t>(rows.size());
  const int shards = static_cast<int>(policies.size());
  const ShardPlan plan(n, static_cast<int>(std::min<std::int64_t>(shards, n / kMinRowsPerShard)));
  mean->resize(3 * n);
  value->resize(n);
  std::vector<std::vector<float>> means(plan.count()), values(plan.count());
  RunShards(plan.count(), [&](int k) {
    const std::vector<int> part(rows.begin() + plan.begin(k), rows.begin() + plan.end(k));
    policies[k].Forward(obs, part, &means[k], &values[k]);
    std::copy(means[k].begin(), means[k].end(), mean->begin() + 3 * plan.begin(k));
    std::copy(values[k].begin(), values[k].end(), value->begin() + plan.begin(k));
  });
}

// Plays episodes [first, first + count) of `seed` to completion with the stochastic policy,
// side by side in a VectorEnv that stops each environment after its episode.
void CollectRollout(const core::Model& model, PolicyNet& net, std::uint64_t seed,
                    std::int64_t first, int count, core::Rng* rng, Rollout* out, PhaseTimes* times) {
  torch::NoGradGuard no_grad;
  const int num_uavs = model.config().num_uavs;
  core::ObservationOptions obs_options;
  obs_options.sensing_range = net->config().sensing_range;
  core::VectorEnv env(model, seed, count, first, core::VectorEnv::AfterEpisode::kStop);
  std::vector<int> last(count * num_uavs, -1);  // latest sample of each (env, uav)
  std::vector<int> step_env;  // environment of this step's samples
  if (out->obs.entity_offset.empty()) out->obs.Clear();
  PolicyInference policy(net);
  const torch::Tensor std_tensor = torch::exp(net->log_std).contiguous();
  const float* s = std_tensor.data_ptr<float>();
  std::vector<float> mean, value;
  std::vector<float> means;  // of every sample of this call, for the log-probabilities
  const std::size_t first_sample = out->size();

  while (!env.all_done()) {
    // Observe every active agent straight into the rollout; the batch reads those rows back.
    auto t = Clock::now();
    const std::size_t base = out->size();
    step_env.clear();
    env.AppendObservations(obs_options, &out->obs, &step_env);
    std::vector<int> rows(step_env.size());
    std::iota(rows.begin(), rows.end(), static_cast<int>(base));
    times->observe += Seconds(t, &t);
    times->agents += static_cast<std::int64_t>(rows.size());
    times->entities += out->obs.entity_offset.back() - out->obs.entity_offset[base];
    policy.Forward(out->obs, rows, &mean, &value);
    std::vector<float> u(3 * step_env.size());
    for (std::size_t r = 0; r < step_env.size(); ++r) {
      for (int d = 0; d < 3; ++d) u[3 * r + d] = mean[3 * r + d] + s[d] * static_cast<float>(rng->Normal());
    }
    means.insert(means.end(), mean.begin(), mean.end());
    const float* v = value.data();

    for (std::size_t r = 0; r < step_env.size(); ++r) {
      const int e = step_env[r], i = out->obs.agent_uav[base + r];
      const int key = e * num_uavs + i;
      out->actions.insert(out->actions.end(), &u[3 * r], &u[3 * r] + 3);
      out->logp.push_back(0.0f);  // filled in after the episodes
      out->value.push_back(v[r]);
      out->reward.push_back(0.0f);
      out->done.push_back(0);
      out->next.push_back(-1);
      out->bootstrap.push_back(0.0f);
      if (last[key] >= 0) out->next[last[key]] = static_cast<int>(base + r);
      last[key] = static_cast<int>(base + r);
      float a[3] = {u[3 * r], u[3 * r + 1], u[3 * r + 2]};
      Project(a, model.config().a_max);
      env.actions()[e][i] = core::Vec3(a[0], a[1], a[2]);
    }
    times->infer += Seconds(t, &t);
    out->env_steps += env.Step();
    times->simulate += Seconds(t, &t);
    for (std::size_t r = 0; r < step_env.size(); ++r) {
      const int e = step_env[r], i = out->obs.agent_uav[base + r];
      out->reward[base + r] = static_cast<float>(env.result(e).rewards[i]);
      const core::UavStatus status = env.state(e).uavs[i].status;
      out->done[base + r] = status == core::UavStatus::kSuccess || status == core::UavStatus::kCollided;
    }
  }
  // The samples' log-probabilities, all at once (row by row the same bits), and the
  // bootstrap values below: inference too.
  auto t = Clock::now();
  const auto n = static_cast<std::int64_t>(means.size() / 3);
  const torch::Tensor logp = GaussianLogProb(torch::from_blob(out->actions.data() + 3 * first_sample, {n, 3}),
                                             torch::from_blob(means.data(), {n, 3}), net->log_std)
                                 .contiguous();
  std::copy(logp.data_ptr<float>(), logp.data_ptr<float>() + n, out->logp.begin() + first_sample);
  // Missions cut by the horizon are bootstrapped with the value of the state they reached.
  core::Observation final_obs;
  final_obs.Clear();
  std::vector<int> cut;  // sample whose chain the horizon cut
  for (int e = 0; e < count; ++e) {
    for (int i = 0; i < num_uavs; ++i) {
      if (env.state(e).uavs[i].status != core::UavStatus::kTimeout || last[e * num_uavs + i] < 0) continue;
      core::AppendAgentObservation(model, env.state(e), i, &final_obs, obs_options);
      cut.push_back(last[e * num_uavs + i]);
    }
  }
  if (!cut.empty()) {
    policy.Forward(final_obs, &mean, &value);
    for (std::size_t k = 0; k < cut.size(); ++k) out->bootstrap[cut[k]] = value[k];
  }
  times->infer += Seconds(t, &t);
  for (int e = 0; e < count; ++e) {
    double total = 0.0;
    for (const core::UavState& u : env.state(e).uavs) {
      total += u.episode_reward;
      ++out->missions;
      out->successes += u.status == core::UavStatus::kSuccess;
      out->collisions += u.status == core::UavStatus::kCollided;
      out->timeouts += u.status == core::UavStatus::kTimeout;
    }
    out->episode_reward.push_back(total);
  }
}

// Old log-probabilities and values under the current (just updated) normaliser.
void Reevaluate(PolicyNet& net, int shards, Rollout* r) {
  torch::NoGradGuard no_grad;
  const std::int64_t n = static_cast<std::int64_t>(r->size());
  const std::int64_t chunk = 4096;
  std::vector<PolicyInference> policies;
  policies.reserve(std::max(shards, 1));
  for (int k = 0; k < std::max(shards, 1); ++k) policies.emplace_back(net);
  std::vector<float> mean, value;
  for (std::int64_t lo = 0; lo < n; lo += chunk) {
    const std::int64_t hi = std::min(n, lo + chunk);
    std::vector<int> rows(hi - lo);
    std::iota(rows.begin(), rows.end(), static_cast<int>(lo));
    ShardedInference(policies, r->obs, rows, &mean, &value);
    const torch::Tensor u = torch::from_blob(r->actions.data() + 3 * lo, {hi - lo, 3});
    const torch::Tensor logp =
        GaussianLogProb(u, torch::from_blob(mean.data(), {hi - lo, 3}), net->log_std).contiguous();
    std::copy(logp.data_ptr<float>(), logp.data_ptr<float>() + (hi - lo), r->logp.begin() + lo);
    std::copy(value.begin(), value.end(), r->value.begin() + lo);
  }
}

}  // namespace

void Rollout::Clear() {
  obs.Clear();
  for (std::vector<float>* v : {&actions, &logp, &value, &reward, &bootstrap, &advantage, &returns}) v->clear();
  done.clear();
  next.clear();
  episode_reward.clear();
  missions = successes = collisions = timeouts = env_steps = 0;
}

void AppendRollout(Rollout&& part, Rollout* into) {
  if (into->empty()) {
    std::swap(*into, part);
    return;
  }
  const int base = static_cast<int>(into->size());
  core::Observation& obs = into->obs;
  if (obs.entity_offset.empty()) obs.Clear();
  const int entity_base = obs.entity_offset.back();
  obs.num_agents += part.obs.num_agents;
  obs.agent_uav.insert(obs.agent_uav.end(), part.obs.agent_uav.begin(), part.obs.agent_uav.end());
  obs.ego.insert(obs.ego.end(), part.obs.ego.begin(), part.obs.ego.end());
  for (std::size_t a = 1; a < part.obs.entity_offset.size(); ++a) {
    obs.entity_offset.push_back(entity_base + part.obs.entity_offset[a]);
  }
  obs.entities.insert(obs.entities.end(), part.obs.entities.begin(), part.obs.entities.end());
  auto append = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
  append(into->actions, part.actions);
  append(into->logp, part.logp);
  append(into->value, part.value);
  append(into->reward, part.reward);
  append(into->done, part.done);
  append(into->bootstrap, part.bootstrap);
  append(into->episode_reward, part.episode_reward);
  for (int next : part.next) into->next.push_back(next < 0 ? next : base + next);
  into->missions += part.missions;
  into->successes += part.successes;
  into->collisions += part.collisions;
  into->timeouts += part.timeouts;
  into->env_steps += part.env_steps;
}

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

void RunningMoments::Add(const std::vector<double>& x) {
  if (x.empty()) return;
  double m = 0.0, v = 0.0;
  for (double a : x) m += a;
  m /= x.size();
  for (double a : x) v += (a - m) * (a - m);
  v /= x.size();
  const double n = static_cast<double>(x.size());
  const double total = count + n, delta = m - mean;
  mean += delta * n / total;
  var = (var * count + v * n + delta * delta * count * n / total) / total;
  count = total;
}

void ScaleRewardsByReturnSpread(double gamma, double clip, RunningMoments* moments, Rollout* r) {
  const std::size_t n = r->reward.size();
  std::vector<double> ret(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {  // time order: a sample's successor comes later
    ret[j] += r->reward[j];
    if (r->next[j] >= 0) ret[r->next[j]] = gamma * ret[j];
  }
  moments->Add(ret);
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

PpoStats PpoUpdate(PolicyNet& net, torch::optim::Adam& opt, torch::optim::Adam& critic_opt,
                   const Rollout& r, const PpoSettings& s, core::Rng* rng, PhaseTimes* times) {
  PhaseTimes unused;
  if (!times) times = &unused;
  if (s.minibatch < 1) throw std::invalid_argument("PpoUpdate: minibatch must be >= 1");
  PpoStats stats;
  const int n = static_cast<int>(r.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  double kl_sum = 0.0, clip_sum = 0.0;
  const std::vector<torch::Tensor> all_params = net->parameters(), critic_params = net->critic_parameters();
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
      StepOptimiser(s.critic_only ? critic_opt : opt, params, grads, s.max_grad_norm, s.shards);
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

namespace {

void PrintTimeShares(const PhaseTimes& t) {
  const double total = t.Total();
  if (total <= 0.0) return;
  std::fprintf(stderr,
               "time shares of PPO iterations (%.1f s): simulate %.1f %%, observe %.1f %%, infer "
               "%.1f %%, update forward %.1f %%, backward %.1f %%, optimiser %.1f %%; %.2f "
               "entities per agent\n",
               total, 100 * t.simulate / total, 100 * t.observe / total, 100 * t.infer / total,
               100 * t.forward / total, 100 * t.backward / total, 100 * t.optimise / total,
               t.agents > 0 ? double(t.entities) / double(t.agents) : 0.0);
}

bool AllFinite(PolicyNet& net) {
  for (const auto& p : net->parameters()) {
    if (!torch::isfinite(p).all().item<bool>()) return false;
  }
  return true;
}

struct TrainerState {
  int iteration = 0;
  std::int64_t env_steps = 0, agent_steps = 0;
  double wall_time_s = 0.0;
  RunningMoments return_moments;  // for ScaleRewardsByReturnSpread
  int dagger_rounds = 0;          // DAgger rounds flown (warm start and DaggerIterate)
  double curriculum_radius = 0.0; // m, the next rollout's start radius (0: the scenario's missions)
  std::vector<CurveRow> curve;
};

std::string CurveCsv(const std::vector<CurveRow>& curve) {
  std::ostringstream out;
  out << "env_steps,agent_steps,mean_episode_reward,success_rate,collision_rate,timeout_rate,"
         "approx_kl,clip_fraction,explained_variance,entropy,learning_rate,epochs,start_radius,"
         "wall_time_s\n";
  for (const CurveRow& r : curve) {
    out << io::Format("%lld,%lld,%.3f,%.5f,%.5f,%.5f,%.6f,%.4f,%.4f,%.4f,%.3g,%d,%.4g,%.2f\n",
                      (long long)r.env_steps, (long long)r.agent_steps, r.mean_episode_reward,
                      r.success_rate, r.collision_rate, r.timeout_rate, r.approx_kl,
                      r.clip_fraction, r.explained_variance, r.entropy, r.learning_rate, r.epochs,
                      r.start_radius, r.wall_time_s);
  }
  return out.str();
}

// Writes to disk on a thread of its own while training goes on (a checkpoint's fsyncs took
// ~1.5 % of a run). One write is in flight at most: the next, or Finish(), waits for it and
// rethrows its error; the destructor waits too.
class BackgroundWriter {
 public:
  void Submit(std::function<void()> write) {
    Finish();
    pending_ = std::async(std::launch::async, std::move(write));
  }
  void Finish() {
    if (pending_.valid()) pending_.get();
  }
  // Rethrows the error of a write that has ended, without waiting for one that has not.
  void RethrowIfFailed() {
    if (pending_.valid() && pending_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) pending_.get();
  }

 private:
  std::future<void> pending_;
};

// The files of a checkpoint directory (see SaveCheckpoint).
const char* const kCheckpointFiles[] = {"model.pt", "optimizer.pt", "critic_optimizer.pt", "state.json"};

// The Adam optimiser's state as named tensors in the policy files' archive format (a module of
// buffers, written by torch::save, read back by our own reader; no byte of a checkpoint reaches
// LibTorch's unpickler):
//   format   int64 [3]: version, number of parameters, amsgrad (0/1)
//   options  float64 [5]: lr, beta1, beta2, eps, weight_decay
//   step_<i>, exp_avg_<i>, exp_avg_sq_<i> (and max_exp_avg_sq_<i> with amsgrad) for each
//   parameter i (the optimiser's order) that has state; step int64 [1], the others the
//   parameter's shape and type.
constexpr std::int64_t kAdamFormat = 1;

const torch::optim::AdamParamState* AdamStateOf(const torch::optim::Adam& opt, const torch::Tensor& p) {
  const auto it = opt.state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
  return it == opt.state().end() ? nullptr : static_cast<const torch::optim::AdamParamState*>(it->second.get());
}

std::string SerializeAdam(const torch::optim::Adam& opt) {
  TORCH_INTERNAL_ASSERT(opt.param_groups().size() == 1);
  const auto& group = opt.param_groups()[0];
  const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
  auto m = std::make_shared<torch::nn::Module>();
  const std::vector<torch::Tensor>& params = group.params();
  m->register_buffer("format", torch::tensor({kAdamFormat, static_cast<std::int64_t>(params.size()),
                                              std::int64_t(o.amsgrad() ? 1 : 0)}));
  m->register_buffer("options", torch::tensor({o.lr(), std::get<0>(o.betas()), std::get<1>(o.betas()),
                                               o.eps(), o.weight_decay()}, torch::kFloat64));
  for (std::size_t i = 0; i < params.size(); ++i) {
    const torch::optim::AdamParamState* st = AdamStateOf(opt, params[i]);
    if (!st) continue;  // no step taken for this parameter yet
    const std::string n = std::to_string(i);
    m->register_buffer("step_" + n, torch::tensor({static_cast<std::int64_t>(st->step())}));
    m->register_buffer("exp_avg_" + n, st->exp_avg().contiguous());
    m->register_buffer("exp_avg_sq_" + n, st->exp_avg_sq().contiguous());
    if (st->max_exp_avg_sq().defined()) m->register_buffer("max_exp_avg_sq_" + n, st->max_exp_avg_sq().contiguous());
  }
  std::ostringstream bytes;
  torch::save(m, bytes);
  return bytes.str();
}

// Restores SerializeAdam's file (`where` names it) into a freshly built `opt` of the same
// parameters, every tensor's shape, type and values checked before anything is allocated or set.
void RestoreAdam(const std::string& where, const std::string& bytes, torch::optim::Adam& opt) {
  const std::map<std::string, StoredTensor> file = ReadArchiveTensors(where, bytes);
  auto fail = [&where](const std::string& tensor, const std::string& what) {
    throw io::ConfigError(where + ": " + tensor + ": " + what);
  };
  std::set<std::string> used;  // names of the file this state has a place for
  auto get = [&](const std::string& name, StoredType type, const std::vector<std::int64_t>& sizes) -> const StoredTensor* {
    const auto it = file.find(name);
    if (it == file.end()) return nullptr;
    used.insert(name);
    const StoredTensor& t = it->second;
    if (t.type != type || t.sizes != sizes) {
      fail(name, "shape " + c10::str(c10::IntArrayRef(t.sizes)) + " of " + ToString(t.type) + ", expected " +
                     c10::str(c10::IntArrayRef(sizes)) + " of " + ToString(type));
    }
    if (!AllFinite(t)) fail(name, "holds NaN or infinite values");
    return &t;
  };
  TORCH_INTERNAL_ASSERT(opt.param_groups().size() == 1);
  auto& group = opt.param_groups()[0];
  const std::vector<torch::Tensor>& params = group.params();
  const StoredTensor* format = get("format", StoredType::kInt64, {3});
  if (!format) fail("format", "missing (not an optimiser state of this version; start a new run)");
  const std::vector<std::int64_t> f = Elements<std::int64_t>(*format);
  if (f[0] != kAdamFormat) fail("format", "version " + std::to_string(f[0]) + " is not supported (1)");
  if (f[1] != static_cast<std::int64_t>(params.size())) {
    fail("format", "value " + std::to_string(f[1]) + " parameters; the training config's net has " +
                       std::to_string(params.size()));
  }
  if (f[2] != 0 && f[2] != 1) fail("format", "amsgrad value " + std::to_string(f[2]) + " is not 0 or 1");
  const bool amsgrad = f[2] == 1;
  const StoredTensor* options = get("options", StoredType::kFloat64, {5});
  if (!options) fail("options", "missing");
  const std::vector<double> o = Elements<double>(*options);
  if (o[0] < 0.0) fail("options", "lr value " + io::Format("%g", o[0]) + " is negative");
  for (int b : {1, 2}) {
    if (o[b] < 0.0 || o[b] >= 1.0) {
      fail("options", "beta" + std::to_string(b) + " value " + io::Format("%g", o[b]) + " must be in [0, 1)");
    }
  }
  if (o[3] <= 0.0) fail("options", "eps value " + io::Format("%g", o[3]) + " must be > 0");
  if (o[4] < 0.0) fail("options", "weight_decay value " + io::Format("%g", o[4]) + " is negative");

  struct Entry {
    std::size_t param;
    std::int64_t step;
    const StoredTensor *exp_avg, *exp_avg_sq, *max_exp_avg_sq;
  };
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string n = std::to_string(i);
    const std::vector<std::int64_t> shape = params[i].sizes().vec();
    const StoredType type = StoredType::kFloat32;
    if (params[i].scalar_type() != torch::kFloat32) throw std::logic_error("optimiser parameter not float32");
    const StoredTensor* step = get("step_" + n, StoredType::kInt64, {1});
    Entry e{i, 0, get("exp_avg_" + n, type, shape), get("exp_avg_sq_" + n, type, shape),
            get("max_exp_avg_sq_" + n, type, shape)};
    const int present = (step != nullptr) + (e.exp_avg != nullptr) + (e.exp_avg_sq != nullptr);
    if (present == 0 && !e.max_exp_avg_sq) continue;
    if (present != 3) fail("step_" + n, "parameter " + n + "'s state is incomplete (needs step, exp_avg, exp_avg_sq)");
    if (amsgrad != (e.max_exp_avg_sq != nullptr)) {
      fail("max_exp_avg_sq_" + n, amsgrad ? "missing (amsgrad)" : "present without amsgrad");
    }
    e.step = Elements<std::int64_t>(*step)[0];
    // Bias correction divides by 1 - beta^step: step 0 is a division by zero.
    if (e.step < 1 || e.step > (std::int64_t(1) << 53)) {
      fail("step_" + n, "value " + std::to_string(e.step) + " must be in [1, 2^53]");
    }
    if (AnyNegative(*e.exp_avg_sq)) fail("exp_avg_sq_" + n, "holds negative values (a second moment)");
    if (e.max_exp_avg_sq && AnyNegative(*e.max_exp_avg_sq)) {
      fail("max_exp_avg_sq_" + n, "holds negative values (a second moment)");
    }
    entries.push_back(e);
  }
  if (file.size() != used.size()) {
    for (const auto& [name, t] : file) {
      if (!used.count(name)) fail(name, "not a tensor of this optimiser's state");
    }
  }
  // Every check passed: set the state (the optimiser is fresh) and the options it was saved with.
  auto tensor = [](const StoredTensor& t) {
    torch::Tensor out = torch::empty(t.sizes, torch::kFloat32);
    if (!t.bytes.empty()) std::memcpy(out.data_ptr(), t.bytes.data(), t.bytes.size());
    return out;
  };
  opt.state().clear();
  for (const Entry& e : entries) {
    auto st = std::make_unique<torch::optim::AdamParamState>();
    st->step(e.step);
    st->exp_avg(tensor(*e.exp_avg));
    st->exp_avg_sq(tensor(*e.exp_avg_sq));
    if (e.max_exp_avg_sq) st->max_exp_avg_sq(tensor(*e.max_exp_avg_sq));
    opt.state()[c10::guts::to_string(params[e.param].unsafeGetTensorImpl())] = std::move(st);
  }
  auto& options_out = static_cast<torch::optim::AdamOptions&>(group.options());
  options_out.lr(o[0]).betas({o[1], o[2]}).eps(o[3]).weight_decay(o[4]).amsgrad(amsgrad);
}

std::string StateJson(const core::Rng& rng, const TrainerState& st) {
  nlohmann::json j;
  j["iteration"] = st.iteration;
  j["env_steps"] = st.env_steps;
  j["agent_steps"] = st.agent_steps;
  j["wall_time_s"] = st.wall_time_s;
  nlohmann::json rs = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rs.push_back(std::to_string(rng.state()[i]));
  j["rng"] = rs;
  nlohmann::json curve = nlohmann::json::array();
  for (const CurveRow& r : st.curve) {
    curve.push_back({r.env_steps, r.agent_steps, r.mean_episode_reward, r.success_rate,
                     r.collision_rate, r.timeout_rate, r.approx_kl, r.clip_fraction,
                     r.explained_variance, r.entropy, r.learning_rate, r.epochs, r.start_radius,
                     r.wall_time_s});
  }
  j["curve"] = curve;
  // Exact doubles: a resumed run scales rewards exactly as the uninterrupted one.
  j["dagger_rounds"] = st.dagger_rounds;
  j["curriculum_radius"] = io::Format("%a", st.curriculum_radius);
  j["return_moments"] = {io::Format("%a", st.return_moments.mean), io::Format("%a", st.return_moments.var),
                         io::Format("%a", st.return_moments.count)};
  return j.dump() + "\n";
}


// A checkpoint is a directory OUT/checkpoints/<iteration>/ holding the trainer's files and the
// manifest OUT/checkpoint.json, written last, that names it with every file's size and CRC-32
// (io::ManifestedDirectory: a kill at any instruction leaves a complete checkpoint named).
io::ManifestedDirectory Checkpoints(const std::string& dir) {
  return io::ManifestedDirectory(dir, {"checkpoint.json", "checkpoints", "iteration", 8});
}

void RestoreState(const std::vector<std::pair<std::string, std::string>>& files, const std::string& where,
                  PolicyNet& net, torch::optim::Adam& opt, torch::optim::Adam& critic_opt,
                  core::Rng* rng, TrainerState* st) {
  auto fail = [](const std::string& at, const std::string& what) {
    throw io::ConfigError(at + ": " + what);
  };
  auto find = [&](const char* name) -> const std::string& {
    for (const auto& f : files) {
      if (f.first == name) return f.second;
    }
    throw io::ConfigError(where + ": checkpoint: file " + name + " missing");
  };
  // Our own readers, every shape and value checked before it is used (no byte of a
  // checkpoint reaches LibTorch's unpickler, which trusts its input).
  LoadPolicyState(where + "/model.pt", find("model.pt"), net);
  RestoreAdam(where + "/optimizer.pt", find("optimizer.pt"), opt);
  RestoreAdam(where + "/critic_optimizer.pt", find("critic_optimizer.pt"), critic_opt);
  const std::string state_path = where + "/state.json";
  try {
    const nlohmann::json j = nlohmann::json::parse(find("state.json"));
    st->iteration = j.at("iteration").get<int>();
    st->env_steps = j.at("env_steps").get<std::int64_t>();
    st->agent_steps = j.at("agent_steps").get<std::int64_t>();
    st->wall_time_s = j.at("wall_time_s").get<double>();
    std::uint64_t s[4];
    for (int i = 0; i < 4; ++i) s[i] = std::stoull(j.at("rng").at(i).get<std::string>());
    rng->set_state(s);
    st->curve.clear();
    for (const auto& r : j.at("curve")) {
      if (r.size() != kCurveFields) throw std::runtime_error("curve row of " + std::to_string(r.size()) + " fields");
      CurveRow c;
      c.env_steps = r.at(0).get<std::int64_t>();
      c.agent_steps = r.at(1).get<std::int64_t>();
      double* d[] = {&c.mean_episode_reward, &c.success_rate, &c.collision_rate, &c.timeout_rate,
                     &c.approx_kl, &c.clip_fraction, &c.explained_variance, &c.entropy,
                     &c.learning_rate};
      for (int k = 0; k < 9; ++k) *d[k] = r.at(2 + k).get<double>();
      c.epochs = r.at(11).get<int>();
      c.start_radius = r.at(12).get<double>();
      c.wall_time_s = r.at(13).get<double>();
      st->curve.push_back(c);
    }
    st->dagger_rounds = j.value("dagger_rounds", 0);
    st->curriculum_radius = std::strtod(j.at("curriculum_radius").get<std::string>().c_str(), nullptr);
    if (!(st->curriculum_radius >= 0.0 && st->curriculum_radius <= 1e4)) {
      throw std::runtime_error("curriculum_radius " + std::to_string(st->curriculum_radius));
    }
    const auto& m = j.at("return_moments");
    st->return_moments.mean = std::strtod(m.at(0).get<std::string>().c_str(), nullptr);
    st->return_moments.var = std::strtod(m.at(1).get<std::string>().c_str(), nullptr);
    st->return_moments.count = std::strtod(m.at(2).get<std::string>().c_str(), nullptr);
  } catch (const std::exception& e) {
    fail(state_path, std::string("state: malformed (") + e.what() + ")");
  }
}

// Appends the samples of `more` to `data`.
void AppendDemoSet(const DemoSet& more, DemoSet* data) {
  if (data->obs.entity_offset.empty()) data->obs.Clear();
  const int base = static_cast<int>(data->obs.entities.size() / core::kEntityFeatures);
  data->obs.agent_uav.insert(data->obs.agent_uav.end(), more.obs.agent_uav.begin(), more.obs.agent_uav.end());
  data->obs.ego.insert(data->obs.ego.end(), more.obs.ego.begin(), more.obs.ego.end());
  data->obs.entities.insert(data->obs.entities.end(), more.obs.entities.begin(), more.obs.entities.end());
  for (int a = 0; a < more.obs.num_agents; ++a) data->obs.entity_offset.push_back(base + more.obs.entity_offset[a + 1]);
  data->obs.num_agents += more.obs.num_agents;
  data->actions.insert(data->actions.end(), more.actions.begin(), more.actions.end());
}

// The DAgger data kept between rounds, as a checkpoint file.
template <typename T>
void PutVector(std::string* out, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  out->append(reinterpret_cast<const char*>(&n), sizeof(n));
  out->append(reinterpret_cast<const char*>(v.data()), n * sizeof(T));
}

template <typename T>
std::vector<T> GetVector(const std::string& b, std::size_t* at) {
  std::uint64_t n = 0;
  if (b.size() - *at < sizeof(n)) throw std::runtime_error("truncated");
  std::memcpy(&n, b.data() + *at, sizeof(n));
  *at += sizeof(n);
  if (n > (b.size() - *at) / sizeof(T)) throw std::runtime_error("truncated");
  std::vector<T> v(n);
  if (n > 0) std::memcpy(v.data(), b.data() + *at, n * sizeof(T));  // data() may be null
  *at += n * sizeof(T);
  return v;
}

std::string SerializeDemoSet(const DemoSet& d) {
  std::string out = "VPDAGGR1";
  PutVector(&out, d.obs.agent_uav);
  PutVector(&out, d.obs.ego);
  PutVector(&out, d.obs.entity_offset);
  PutVector(&out, d.obs.entities);
  PutVector(&out, d.actions);
  return out;
}

DemoSet ParseDemoSet(const std::string& b) {
  if (b.compare(0, 8, "VPDAGGR1") != 0) throw std::runtime_error("not a DAgger data file");
  std::size_t at = 8;
  DemoSet d;
  d.obs.agent_uav = GetVector<int>(b, &at);
  d.obs.ego = GetVector<float>(b, &at);
  d.obs.entity_offset = GetVector<int>(b, &at);
  d.obs.entities = GetVector<float>(b, &at);
  d.actions = GetVector<float>(b, &at);
  d.obs.num_agents = static_cast<int>(d.obs.agent_uav.size());
  const std::size_t n = d.obs.agent_uav.size();
  bool ok = at == b.size() && d.obs.ego.size() == n * core::kEgoFeatures && d.actions.size() == 3 * n &&
            d.obs.entity_offset.size() == n + 1 && d.obs.entity_offset.front() == 0 &&
            std::size_t(d.obs.entity_offset.back()) * core::kEntityFeatures == d.obs.entities.size();
  for (std::size_t a = 0; ok && a < n; ++a) ok = d.obs.entity_offset[a] <= d.obs.entity_offset[a + 1];
  if (!ok) throw std::runtime_error("inconsistent sizes");
  return d;
}

constexpr const char* kDaggerDataFile = "dagger_data.bin";

}  // namespace

TrainConfig LoadTrainConfig(const std::string& path) {
  using io::Bound;
  io::MapReader r(io::LoadYamlFile(path), path);
  TrainConfig c;
  r.Read("algo", &c.algo);
  if (c.algo != "dream" && c.algo != "nno") r.Fail("algo", "value '" + c.algo + "' must be dream or nno");
  r.Read("pooling", &c.pooling);
  if (c.pooling != "mean" && c.pooling != "sum" && c.pooling != "max") {
    r.Fail("pooling", "value '" + c.pooling + "' must be mean, sum or max");
  }
  r.Read("nno_k", &c.nno_k, 1, 64);
  r.Read("sensing_range", &c.sensing_range, Bound::kPositive);
  r.Read("hidden1", &c.hidden1, 1, 4096);
  r.Read("hidden2", &c.hidden2, 1, 4096);
  r.Read("embedding", &c.embedding, 1, 1024);
  r.Read("init_log_std", &c.init_log_std);
  r.Read("canonical_frame", &c.canonical_frame);
  r.Read("nno_presence", &c.nno_presence);
  if (c.nno_presence && c.algo != "nno") r.Fail("nno_presence", "value true needs algo nno");
  r.Read("episodes_per_iteration", &c.episodes_per_iteration, 1, 100000);
  r.Read("epochs", &c.epochs, 1, 1000);
  r.Read("minibatch", &c.minibatch, 1, 1 << 20);
  r.Read("learning_rate", &c.learning_rate, Bound::kPositive);
  r.Read("adam_beta1", &c.adam_beta1, Bound::kNonNegative);
  r.Read("adam_beta2", &c.adam_beta2, Bound::kNonNegative);
  r.Read("gamma", &c.gamma, Bound::kNonNegative);
  r.Read("gae_lambda", &c.gae_lambda, Bound::kNonNegative);
  r.Read("clip", &c.clip, Bound::kPositive);
  r.Read("entropy_coef", &c.entropy_coef, Bound::kNonNegative);
  r.Read("value_coef", &c.value_coef, Bound::kNonNegative);
  r.Read(
      "max_grad_norm", &c.max_grad_norm,
      [](double v) { return v > 0.0 && v <= std::numeric_limits<float>::max(); },
      "must be > 0 and a float's range (clip_grad_norm_ takes it as a float)");
  r.Read("reward_scale", &c.reward_scale, Bound::kPositive);
  r.Read("normalize_returns", &c.normalize_returns);
  r.Read("reward_clip", &c.reward_clip, Bound::kPositive);
  r.Read("bootstrap_timeouts", &c.bootstrap_timeouts);
  r.Read("value_clip", &c.value_clip, Bound::kNonNegative);
  r.Read("target_kl", &c.target_kl, Bound::kNonNegative);
  r.Read("lr_schedule", &c.lr_schedule);
  if (c.lr_schedule != "constant" && c.lr_schedule != "linear") {
    r.Fail("lr_schedule", "value '" + c.lr_schedule + "' must be constant or linear");
  }
  r.Read("lr_final_fraction", &c.lr_final_fraction, Bound::kNonNegative);
  r.Read("entropy_final_fraction", &c.entropy_final_fraction, Bound::kNonNegative);
  r.Read("schedule_steps", &c.schedule_steps, [](long long v) { return v >= 0; }, "must be >= 0");
  r.Read("log_std_min", &c.log_std_min);
  r.Read("log_std_max", &c.log_std_max);
  r.Read("threads", &c.threads, 1, 256);
  r.Read("checkpoint_every", &c.checkpoint_every, 1, 1000000);
  r.Read("snapshot_every", &c.snapshot_every, 0, 1000000);
  r.Read("bc_epochs", &c.bc_epochs, 0, 100000);
  r.Read("bc_minibatch", &c.bc_minibatch, 1, 1 << 20);
  r.Read("bc_learning_rate", &c.bc_learning_rate, Bound::kPositive);
  r.Read("dagger_rounds", &c.dagger_rounds, 0, 1000);
  r.Read("dagger_episodes", &c.dagger_episodes, 1, 1000000);
  r.Read("dagger_epochs", &c.dagger_epochs, 1, 1000);
  r.Read("dagger_beta", &c.dagger_beta, Bound::kNonNegative);
  r.Read("critic_warmup_iterations", &c.critic_warmup_iterations, 0, 1000000);
  r.Read("freeze_normalizer", &c.freeze_normalizer);
  r.Read("uavs_min", &c.uavs_min, 0, 1000);
  r.Read("uavs_max", &c.uavs_max, 0, 1000);
  r.Read("nces_min", &c.nces_min, -1, 1000);
  r.Read("nces_max", &c.nces_max, -1, 1000);
  r.Read("curriculum_radius", &c.curriculum_radius, Bound::kNonNegative);
  r.Read("curriculum_growth", &c.curriculum_growth, Bound::kPositive);
  r.Read("curriculum_success", &c.curriculum_success, Bound::kNonNegative);
  r.Read("curriculum_full_radius", &c.curriculum_full_radius, Bound::kPositive);
  r.Read("curriculum_keep", &c.curriculum_keep, Bound::kNonNegative);
  r.Finish();
  auto in_unit = [&r](const char* key, double v, bool open_top) {
    if (v < 0.0 || v > 1.0 || (open_top && v == 1.0)) {
      r.Fail(key, "value " + std::to_string(v) + (open_top ? " must be in [0, 1)" : " must be in [0, 1]"));
    }
  };
  in_unit("gamma", c.gamma, false);
  in_unit("gae_lambda", c.gae_lambda, false);
  // Adam divides by 1 - beta^t: beta = 1 is a division by zero, beta > 1 a sign flip.
  in_unit("adam_beta1", c.adam_beta1, true);
  in_unit("adam_beta2", c.adam_beta2, true);
  // The expert's action is taken with probability beta / 2^round.
  in_unit("dagger_beta", c.dagger_beta, false);
  in_unit("lr_final_fraction", c.lr_final_fraction, false);
  in_unit("entropy_final_fraction", c.entropy_final_fraction, false);
  in_unit("curriculum_success", c.curriculum_success, false);
  in_unit("curriculum_keep", c.curriculum_keep, false);
  if (c.uavs_max > 0 && !(1 <= c.uavs_min && c.uavs_min <= c.uavs_max)) {
    r.Fail("uavs_min", "value " + std::to_string(c.uavs_min) + " must be in [1, uavs_max " +
                           std::to_string(c.uavs_max) + "]");
  }
  if (c.nces_max >= 0 && !(0 <= c.nces_min && c.nces_min <= c.nces_max)) {
    r.Fail("nces_min", "value " + std::to_string(c.nces_min) + " must be in [0, nces_max " +
                           std::to_string(c.nces_max) + "]");
  }
  if (c.curriculum_radius > 0.0 && !(c.curriculum_growth > 1.0)) {
    r.Fail("curriculum_growth", "value " + std::to_string(c.curriculum_growth) + " must exceed 1");
  }
  if (!(c.log_std_min < c.log_std_max) || c.log_std_min < -20.0 || c.log_std_max > 5.0) {
    r.Fail("log_std_min", "bounds [" + std::to_string(c.log_std_min) + ", " +
                              std::to_string(c.log_std_max) + "] must satisfy -20 <= min < max <= 5");
  }
  if (c.init_log_std < c.log_std_min || c.init_log_std > c.log_std_max) {
    r.Fail("init_log_std", "value " + std::to_string(c.init_log_std) + " must lie within [log_std_min, log_std_max]");
  }
  return c;
}

struct LocalTrainer::Impl {
  Impl(const TrainConfig& c, std::vector<TrainWorld> w, std::uint64_t seed)
      : config(c),
        worlds(std::move(w)),
        // The caching allocator (cpu_allocator.h) is switched on before any training thread runs.
        net((UseCachingCpuAllocator(), SetComputeThreads(1), torch::manual_seed(seed), PolicyNet(MakeNetConfig(c)))),
        opt(net->parameters(), torch::optim::AdamOptions(c.learning_rate).betas({c.adam_beta1, c.adam_beta2})),
        critic_opt(net->critic_parameters(),
                   torch::optim::AdamOptions(c.learning_rate).betas({c.adam_beta1, c.adam_beta2})),
        rng(core::DeriveSeed(seed, 0x7121A1)),
        t0(Clock::now()) {
    st.curriculum_radius = c.curriculum_radius;
  }

  // Fine-tuning: every parameter and buffer (input statistics included) of a trained policy.
  void CopyFrom(const std::string& path) {
    const EncoderKind kind = net->config().encoder;
    PolicyNet init = LoadPolicy(path, &kind);
    const NetConfig& a = init->config();
    const NetConfig& b = net->config();
    if (a.hidden1 != b.hidden1 || a.hidden2 != b.hidden2 || a.embedding != b.embedding ||
        a.nno_k != b.nno_k || a.pooling != b.pooling || a.sensing_range != b.sensing_range ||
        a.canonical_frame != b.canonical_frame || a.nno_presence != b.nno_presence) {
      throw io::ConfigError(path + ": architecture: differs from the training config (hidden "
                            "sizes, embedding, nno_k, pooling, sensing_range, canonical_frame or nno_presence)");
    }
    torch::NoGradGuard no_grad;
    auto src = init->named_parameters();
    for (auto& p : net->named_parameters()) p.value().copy_(src[p.key()]);
    auto src_buffers = init->named_buffers();
    for (auto& b : net->named_buffers()) b.value().copy_(src_buffers[b.key()]);
    net->log_std.fill_(config.init_log_std);  // the exploration noise is the config's
  }

  // Warm start: the actor imitates the expert; the value head learns from scratch in PPO.
  void WarmStart(bool progress) {
    data.obs.Clear();
    data.actions.clear();
    bool any_demos = false;
    for (const TrainWorld& w : worlds) {
      if (w.bc_demos.empty()) continue;
      if (!any_demos) {
        data = LoadDemoSet(w.bc_demos, net->config().sensing_range);
      } else {
        AppendDemoSet(LoadDemoSet(w.bc_demos, net->config().sensing_range), &data);
      }
      any_demos = true;
    }
    if (any_demos) {
      const BcReport bc = BehaviourClone(net, data, config, &rng);
      if (progress) {
        std::cerr << "behaviour cloning: " << bc.samples << " samples, " << config.bc_epochs
                  << " epochs, action MSE " << bc.first_loss << " -> " << bc.last_loss << " in "
                  << bc.wall_time_s << " s\n";
      }
    }
    if (data.obs.entity_offset.empty()) data.obs.Clear();
    for (int round = 0; round < config.dagger_rounds; ++round) DaggerStep(progress, /*fit_normalizer=*/false);
  }

  // One DAgger round in every world with an expert, then a refit on all data so far. With
  // fit_normalizer the input statistics also take in the round's new states (the warm start's
  // rounds keep those of the demonstrations, which the cloned actor was fitted to).
  IterationReport DaggerStep(bool progress, bool fit_normalizer) {
    const int first_new = data.obs.num_agents;
    const int round = st.dagger_rounds;
    // The expert's action is taken with probability beta, halved every round.
    const double beta = std::ldexp(config.dagger_beta, -std::min(round, 1000));
    IterationReport report;
    double success = 0.0;
    int flown = 0;
    for (const TrainWorld& w : worlds) {
      const std::size_t before = data.size(), entities = data.obs.entities.size();
      if (w.expert) {
        const std::int64_t first = 1000000 + std::int64_t(round) * config.dagger_episodes;
        const DaggerReport d = DrawsWorlds() ? DaggerRoundInDrawnWorlds(w, first, beta)
                                             : DaggerRound(*w.model, net, w.expert, w.seed, first,
                                                           config.dagger_episodes, beta, &rng, &data);
        report.agent_steps += d.samples;
        success += d.success_rate();
        ++flown;
      }
      const std::size_t n = data.size() - before, e = data.obs.entities.size() - entities;
      report.experience_bytes.push_back(static_cast<std::int64_t>(
          n * sizeof(float) * (core::kEgoFeatures + 3) + e * sizeof(float)));
    }
    report.success_rate = success / std::max(1, flown);
    if (fit_normalizer && data.obs.num_agents > first_new) {
      std::vector<int> rows(data.obs.num_agents - first_new);
      std::iota(rows.begin(), rows.end(), first_new);
      net->UpdateNormalizer(MakeBatch(data.obs, rows));
    }
    TrainConfig round_config = config;
    round_config.bc_epochs = config.dagger_epochs;
    const BcReport bc = BehaviourClone(net, data, round_config, &rng, /*update_normalizer=*/false);
    ++st.dagger_rounds;
    if (progress) {
      std::cerr << "dagger round " << round + 1 << ": beta " << beta << ", policy success "
                << 100.0 * report.success_rate << " %, " << report.agent_steps << " new samples, "
                << data.size() << " in all, action MSE " << bc.last_loss << ", "
                << std::chrono::duration<double>(Clock::now() - t0).count() << " s since start\n";
    }
    return report;
  }

  bool DrawsWorlds() const { return config.uavs_max > 0 || config.nces_max >= 0; }

  // A DAgger round whose episodes each draw their world as the rollouts do (at the scenario's
  // own starts), so the student is labelled in the densities it will be trained and judged in.
  DaggerReport DaggerRoundInDrawnWorlds(const TrainWorld& w, std::int64_t first, double beta) {
    DaggerReport all;
    for (std::int64_t episode = first; episode < first + config.dagger_episodes; ++episode) {
      const core::Model world = RolloutWorld(*w.model, w.seed, episode, /*start_radius=*/0.0);
      const DaggerReport d = DaggerRound(world, net, w.expert, w.seed, episode, 1, beta, &rng, &data);
      all.samples += d.samples;
      all.missions += d.missions;
      all.successes += d.successes;
    }
    return all;
  }

  // The world a rollout episode flies: the scenario, with its UAV and NCE counts drawn for
  // this episode (uavs_max, nces_max) and its starts moved near the destinations
  // (the curriculum's start_radius, while it runs); with neither, a copy of the scenario's own.
  core::Model RolloutWorld(const core::Model& base, std::uint64_t seed, std::int64_t episode,
                           double start_radius) const {
    core::ScenarioConfig c = base.config();
    core::Rng draw(core::DeriveSeed(seed, 0xDE4517, static_cast<std::uint64_t>(episode)));
    auto uniform_int = [&draw](int lo, int hi) {
      return std::min(hi, lo + static_cast<int>(draw.Uniform() * (hi - lo + 1)));
    };
    if (config.uavs_max > 0) c.num_uavs = uniform_int(config.uavs_min, config.uavs_max);
    if (config.nces_max >= 0) c.num_nces = uniform_int(config.nces_min, config.nces_max);
    if (start_radius > 0.0) c.start_radius = start_radius;  // 0: the scenario's own starts
    return core::Model(std::move(c), base.structure());
  }

  // One PPO iteration; false if it diverged (nothing is counted then).
  bool Iterate(std::int64_t schedule_env_steps, PpoStats* update, Rollout* r,
               std::vector<std::int64_t>* experience_bytes = nullptr) {
    const double start_radius = st.curriculum_radius;
    const std::int64_t first = static_cast<std::int64_t>(st.iteration) * config.episodes_per_iteration;
    const bool drawn = DrawsWorlds();
    // Flying the scenario's missions (after the curriculum, or without one), the first `near`
    // episodes still start near their destinations.
    const int near = start_radius == 0.0 ? static_cast<int>(std::lround(config.curriculum_keep *
                                                                         config.episodes_per_iteration))
                                         : 0;
    auto episode_radius = [&](int k) { return k < near ? config.curriculum_full_radius : start_radius; };
    // Episodes [begin, end) of world w into *out, their action noise from *noise.
    auto collect = [&](const TrainWorld& w, int begin, int end, core::Rng* noise, Rollout* out,
                       PhaseTimes* times) {
      if (!drawn) {
        // One VectorEnv per start distribution (at most two).
        for (int k = begin; k < end;) {
          const int count = k < near ? std::min(near, end) - k : end - k;
          CollectRollout(RolloutWorld(*w.model, w.seed, first + k, episode_radius(k)), net, w.seed,
                         first + k, count, noise, out, times);
          k += count;
        }
      } else {
        // Each episode its own world: its own counts, so one episode per VectorEnv.
        for (int k = begin; k < end; ++k) {
          CollectRollout(RolloutWorld(*w.model, w.seed, first + k, episode_radius(k)), net, w.seed,
                         first + k, 1, noise, out, times);
        }
      }
    };
    // With several threads the episodes are split into contiguous parts flown side by side,
    // each with action noise of its own generator (seeded from the trainer's, so a resume
    // replays it) and merged in episode order: a rollout step of ~100 agents is too small to
    // split one forward pass over cores, whole environments are not.
    const ShardPlan parts(config.episodes_per_iteration, config.threads);
    for (const TrainWorld& w : worlds) {
      const std::size_t samples = r->size(), entities = r->obs.entities.size();
      if (parts.count() == 1) {
        collect(w, 0, config.episodes_per_iteration, &rng, r, &phase_times);
      } else {
        std::vector<core::Rng> noise;
        for (int p = 0; p < parts.count(); ++p) noise.emplace_back(rng.NextU64());
        std::vector<Rollout>& part = rollout_parts;
        part.resize(parts.count());
        for (Rollout& p : part) p.Clear();
        std::vector<PhaseTimes> part_times(parts.count());
        const Clock::time_point start = Clock::now();
        RunShards(parts.count(), [&](int p) {
          collect(w, static_cast<int>(parts.begin(p)), static_cast<int>(parts.end(p)), &noise[p], &part[p],
                  &part_times[p]);
        });
        // The threads' phase times overlap: the wall time is shared out in their proportions.
        const double wall = std::chrono::duration<double>(Clock::now() - start).count();
        double busy = 0.0;
        for (const PhaseTimes& t : part_times) busy += t.simulate + t.observe + t.infer;
        const double scale = busy > 0.0 ? wall / busy : 0.0;
        for (int p = 0; p < parts.count(); ++p) {
          AppendRollout(std::move(part[p]), r);  // the first swaps buffers with r, reused next time
          phase_times.simulate += scale * part_times[p].simulate;
          phase_times.observe += scale * part_times[p].observe;
          phase_times.infer += scale * part_times[p].infer;
          phase_times.agents += part_times[p].agents;
          phase_times.entities += part_times[p].entities;
        }
      }
      if (experience_bytes) {
        // Per sample: ego features, action (3), reward, done; plus the observed entities.
        const std::size_t n = r->size() - samples, e = r->obs.entities.size() - entities;
        experience_bytes->push_back(static_cast<std::int64_t>(
            n * (sizeof(float) * (core::kEgoFeatures + 3 + 1) + 1) + e * sizeof(float)));
      }
    }
    if (!config.freeze_normalizer) {
      net->UpdateNormalizer(MakeBatch(r->obs));
      Reevaluate(net, config.threads, r);  // old log-probabilities and values under the new statistics
    }
    for (float& x : r->reward) x *= static_cast<float>(config.reward_scale);
    if (config.normalize_returns) {
      ScaleRewardsByReturnSpread(config.gamma, config.reward_clip, &st.return_moments, r);
    }
    ComputeGae(r->reward, r->value, r->done, r->next, config.gamma, config.gae_lambda, &r->advantage,
               &r->returns, config.bootstrap_timeouts ? &r->bootstrap : nullptr);
    const double explained_variance = ExplainedVariance(r->value, r->returns);

    // Learning rate: constant, or linear from learning_rate down to lr_final_fraction of it
    // over the schedule's horizon (CleanRL's anneal_lr, SB3's linear schedule); the entropy
    // bonus likewise down to entropy_final_fraction.
    const std::int64_t horizon = config.schedule_steps > 0 ? config.schedule_steps : schedule_env_steps;
    const double done = horizon > 0 ? std::min(1.0, double(st.env_steps) / double(horizon)) : 0.0;
    double lr = config.learning_rate;
    if (config.lr_schedule == "linear") lr *= 1.0 - done * (1.0 - config.lr_final_fraction);
    const double entropy_coef = config.entropy_coef * (1.0 - done * (1.0 - config.entropy_final_fraction));
    for (auto* o : {&opt, &critic_opt}) {
      for (auto& group : o->param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
    PpoSettings ppo;
    ppo.epochs = config.epochs;
    ppo.minibatch = config.minibatch;
    ppo.clip = config.clip;
    ppo.value_coef = config.value_coef;
    ppo.entropy_coef = entropy_coef;
    ppo.value_clip = config.value_clip;
    ppo.max_grad_norm = config.max_grad_norm;
    ppo.target_kl = config.target_kl;
    ppo.log_std_min = config.log_std_min;
    ppo.log_std_max = config.log_std_max;
    ppo.critic_only = st.iteration < config.critic_warmup_iterations;
    ppo.shards = config.threads;
    *update = PpoUpdate(net, opt, critic_opt, *r, ppo, &rng, &phase_times);
    if (update->diverged || !AllFinite(net)) return false;

    ++st.iteration;
    st.env_steps += r->env_steps;
    st.agent_steps += static_cast<std::int64_t>(r->size());
    st.wall_time_s = wall_before + std::chrono::duration<double>(Clock::now() - t0).count();
    CurveRow row;
    row.env_steps = st.env_steps;
    row.agent_steps = st.agent_steps;
    row.mean_episode_reward =
        std::accumulate(r->episode_reward.begin(), r->episode_reward.end(), 0.0) / r->episode_reward.size();
    row.success_rate = double(r->successes) / r->missions;
    row.collision_rate = double(r->collisions) / r->missions;
    row.timeout_rate = double(r->timeouts) / r->missions;
    row.approx_kl = update->approx_kl;
    row.clip_fraction = update->clip_fraction;
    row.explained_variance = explained_variance;
    row.entropy = (net->log_std + 0.5 * std::log(2.0 * M_PI * M_E)).sum().item<double>();
    row.learning_rate = lr;
    row.epochs = update->epochs_run;
    row.wall_time_s = st.wall_time_s;
    row.start_radius = start_radius;
    st.curve.push_back(row);
    if (start_radius > 0.0 && row.success_rate >= config.curriculum_success) {
      st.curriculum_radius *= config.curriculum_growth;
      // Past the full radius: the scenario's own missions for the rest of the run.
      if (st.curriculum_radius > config.curriculum_full_radius) st.curriculum_radius = 0.0;
    }
    return true;
  }

  std::vector<std::pair<std::string, std::string>> Files() {
    std::vector<std::pair<std::string, std::string>> files = {{kCheckpointFiles[0], SerializePolicy(net)},
                                                              {kCheckpointFiles[1], SerializeAdam(opt)},
                                                              {kCheckpointFiles[2], SerializeAdam(critic_opt)},
                                                              {kCheckpointFiles[3], StateJson(rng, st)}};
    if (data.size() > 0) files.emplace_back(kDaggerDataFile, SerializeDemoSet(data));
    return files;
  }

  void Restore(const std::vector<std::pair<std::string, std::string>>& files, const std::string& where) {
    RestoreState(files, where, net, opt, critic_opt, &rng, &st);
    data = DemoSet();
    data.obs.Clear();
    for (const auto& [name, bytes] : files) {
      if (name != kDaggerDataFile) continue;
      try {
        data = ParseDemoSet(bytes);
      } catch (const std::exception& e) {
        throw io::ConfigError(where + "/" + kDaggerDataFile + ": DAgger data: malformed (" + e.what() + ")");
      }
    }
    wall_before = st.wall_time_s;
    t0 = Clock::now();
  }

  TrainConfig config;
  std::vector<TrainWorld> worlds;
  PolicyNet net;
  torch::optim::Adam opt, critic_opt;
  core::Rng rng;
  TrainerState st;
  DemoSet data;            // demonstrations and DAgger labels so far (kept for DaggerStep)
  std::vector<Rollout> rollout_parts;  // flown side by side; kept so their buffers are reused
  PhaseTimes phase_times;  // of this process's PPO iterations
  Clock::time_point t0;    // the curve's wall time includes the warm start
  double wall_before = 0.0;
};

LocalTrainer::LocalTrainer(const TrainConfig& config, std::vector<TrainWorld> worlds, std::uint64_t seed,
                           const std::string& init_policy)
    : impl_(std::make_unique<Impl>(config, std::move(worlds), seed)) {
  if (!init_policy.empty()) impl_->CopyFrom(init_policy);
}

LocalTrainer::~LocalTrainer() = default;

void LocalTrainer::WarmStart(bool progress) { impl_->WarmStart(progress); }

IterationReport LocalTrainer::DaggerIterate() {
  SetComputeThreads(1);  // config.threads are shards of one thread each (data_parallel.h)
  return impl_->DaggerStep(/*progress=*/false, /*fit_normalizer=*/!impl_->config.freeze_normalizer);
}

IterationReport LocalTrainer::Iterate() {
  if (impl_->config.entropy_final_fraction != 1.0 && impl_->config.schedule_steps == 0) {
    throw io::ConfigError("entropy_final_fraction: value " + std::to_string(impl_->config.entropy_final_fraction) +
                          " needs a step budget (schedule_steps); a stepped trainer has none");
  }
  if (impl_->config.lr_schedule != "constant" && impl_->config.schedule_steps == 0) {
    throw io::ConfigError("lr_schedule: value '" + impl_->config.lr_schedule +
                          "' needs a step budget (schedule_steps); a stepped trainer has none");
  }
  SetComputeThreads(1);  // config.threads are shards of one thread each (data_parallel.h)
  IterationReport report;
  PpoStats update;
  Rollout r;
  report.diverged = !impl_->Iterate(0, &update, &r, &report.experience_bytes);
  report.env_steps = r.env_steps;
  report.agent_steps = static_cast<std::int64_t>(r.size());
  if (r.missions > 0) {
    report.success_rate = double(r.successes) / r.missions;
    report.collision_rate = double(r.collisions) / r.missions;
    report.timeout_rate = double(r.timeouts) / r.missions;
  }
  return report;
}

PolicyParameters LocalTrainer::Parameters() const {
  PolicyParameters p;
  for (const auto& t : impl_->net->parameters()) {
    const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
    p.weights.insert(p.weights.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  }
  auto buffers = impl_->net->named_buffers();
  auto doubles = [&](const char* name) {
    const torch::Tensor c = buffers[name].contiguous();
    return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  };
  p.ego = {doubles("ego_mean"), doubles("ego_var"), doubles("ego_count").at(0)};
  p.entities = {doubles("ent_mean"), doubles("ent_var"), doubles("ent_count").at(0)};
  return p;
}

void LocalTrainer::SetParameters(const PolicyParameters& p) {
  torch::NoGradGuard no_grad;
  std::size_t offset = 0;
  auto params = impl_->net->parameters();
  std::size_t total = 0;
  for (const auto& t : params) total += static_cast<std::size_t>(t.numel());
  if (p.weights.size() != total) {
    throw std::invalid_argument("parameters: " + std::to_string(p.weights.size()) + " weights for a net of " +
                                std::to_string(total));
  }
  for (auto& t : params) {
    const std::int64_t n = t.numel();
    t.copy_(torch::from_blob(const_cast<float*>(p.weights.data() + offset), t.sizes()));
    offset += static_cast<std::size_t>(n);
  }
  auto buffers = impl_->net->named_buffers();
  auto put = [&](const char* name, const std::vector<double>& v) {
    torch::Tensor& b = buffers[name];
    if (static_cast<std::int64_t>(v.size()) != b.numel()) {
      throw std::invalid_argument(std::string("parameters: ") + name + " of " + std::to_string(v.size()) +
                                  " values for " + std::to_string(b.numel()));
    }
    b.copy_(torch::from_blob(const_cast<double*>(v.data()), b.sizes(), torch::kFloat64));
  };
  put("ego_mean", p.ego.mean);
  put("ego_var", p.ego.var);
  put("ego_count", {p.ego.count});
  put("ent_mean", p.entities.mean);
  put("ent_var", p.entities.var);
  put("ent_count", {p.entities.count});
}

double LocalTrainer::ValidationSuccess(const core::Model& model, std::uint64_t seed, std::int64_t first,
                                       int count) {
  torch::NoGradGuard no_grad;
  SetComputeThreads(1);  // config.threads are shards of one thread each (data_parallel.h)
  PolicyNet& net = impl_->net;
  const int num_uavs = model.config().num_uavs;
  core::ObservationOptions options;
  options.sensing_range = net->config().sensing_range;
  core::Observation obs;
  std::vector<core::Vec3> actions(num_uavs);
  core::StepResult result;
  std::int64_t missions = 0, successes = 0;
  PolicyInference policy(net);
  std::vector<float> mean, value;
  for (std::int64_t episode = first; episode < first + count; ++episode) {
    core::EpisodeState state;
    core::ResetEpisode(model, seed, episode, &state);
    while (!state.done) {
      core::BuildObservation(model, state, &obs, options);
      for (core::Vec3& a : actions) a.setZero();
      if (obs.num_agents > 0) {
        policy.Forward(obs, &mean, &value);
        const float* m = mean.data();
        for (int r = 0; r < obs.num_agents; ++r) {
          float a[3] = {m[3 * r], m[3 * r + 1], m[3 * r + 2]};
          Project(a, model.config().a_max);
          actions[obs.agent_uav[r]] = core::Vec3(a[0], a[1], a[2]);
        }
      }
      core::Step(model, actions, &state, &result);
    }
    for (const core::UavState& u : state.uavs) {
      ++missions;
      successes += u.status == core::UavStatus::kSuccess;
    }
  }
  return missions > 0 ? double(successes) / missions : 0.0;
}

std::vector<std::pair<std::string, std::string>> LocalTrainer::SaveState() const { return impl_->Files(); }

void LocalTrainer::LoadState(const std::vector<std::pair<std::string, std::string>>& files,
                             const std::string& where) {
  impl_->Restore(files, where);
}

std::string LocalTrainer::PolicyFileBytes() const { return SerializePolicy(impl_->net); }

int LocalTrainer::iteration() const { return impl_->st.iteration; }
std::int64_t LocalTrainer::env_steps() const { return impl_->st.env_steps; }
std::int64_t LocalTrainer::agent_steps() const { return impl_->st.agent_steps; }

void CheckDrawnWorldsFit(const TrainConfig& config, const core::Model& model) {
  if (config.uavs_max <= 0 && config.nces_max < 0) return;
  core::ScenarioConfig largest = model.config();
  if (config.uavs_max > 0) largest.num_uavs = config.uavs_max;
  if (config.nces_max >= 0) largest.num_nces = config.nces_max;
  try {
    core::Model check(std::move(largest), model.structure());
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(std::string("uavs_max/nces_max: ") + e.what());
  }
}

TrainOutcome Train(const TrainConfig& config, const TrainRequest& request) {
  if (request.env_steps <= 0) {
    throw io::ConfigError("--steps: value " + std::to_string(request.env_steps) + " must be > 0");
  }
  const core::Model model = core::Model::Load(request.scenario);
  CheckDrawnWorldsFit(config, model);
  // A fresh run must not mix its curve, policy and checkpoints with another run's.
  io::PrepareRunDirectory(request.out_dir, request.resume, request.force,
                          {"checkpoint.json", "checkpoints", "checkpoint", "checkpoint.tmp",
                           "checkpoint.old", "policy.pt", "learning_curve.csv", "snapshots"});
  if (request.resume && !fs::exists(fs::path(request.out_dir) / "checkpoint.json") &&
      fs::exists(fs::path(request.out_dir) / "checkpoint")) {
    throw io::ConfigError(request.out_dir + "/checkpoint: checkpoint: written by an older version "
                          "without a manifest; cannot be verified, start a new run");
  }
  if (config.dagger_rounds > 0 && !request.expert) {
    throw io::ConfigError("dagger_rounds: value " + std::to_string(config.dagger_rounds) +
                          " needs an expert controller (--expert)");
  }
  TrainWorld world;
  world.model = &model;
  world.seed = request.seed;
  world.expert = request.expert;
  world.bc_demos = request.bc_demos;
  LocalTrainer trainer(config, {world}, request.seed);
  LocalTrainer::Impl& t = *trainer.impl_;
  const auto checkpoint = request.resume ? Checkpoints(request.out_dir).Read() : std::nullopt;
  const bool resumed = checkpoint.has_value();
  if (resumed) {
    t.Restore(checkpoint->files, checkpoint->directory);
  } else if (request.resume) {
    std::cerr << "no checkpoint in " << request.out_dir << "/checkpoint: starting fresh\n";
  }
  t.t0 = Clock::now();  // the curve's wall time includes the warm start
  if (!resumed) {
    if (!request.init_policy.empty()) t.CopyFrom(request.init_policy);
    t.WarmStart(/*progress=*/true);
    t.data = DemoSet();  // PPO does not use it: give the memory back
  }

  const std::string policy_path = request.out_dir + "/policy.pt";
  const std::string curve_path = request.out_dir + "/learning_curve.csv";
  TrainOutcome outcome;
  BackgroundWriter writer;  // the bytes are taken here, written while the next iteration runs
  Rollout r;  // cleared each iteration, its buffers reused
  while (t.st.env_steps < request.env_steps) {
    writer.RethrowIfFailed();  // a failed write stops the run at once
    r.Clear();
    PpoStats update;
    if (!t.Iterate(request.env_steps, &update, &r)) {
      // The last checkpoint, if any, whole on disk before it is named; a failed write is
      // reported after the divergence.
      std::exception_ptr write_error;
      try {
        writer.Finish();
      } catch (...) {
        write_error = std::current_exception();
      }
      // Name a checkpoint only if one exists (from this run or the one it resumed).
      const fs::path manifest = fs::path(request.out_dir) / "checkpoint.json";
      std::cerr << "error: " << request.out_dir << ": training: diverged at iteration "
                << t.st.iteration << " (non-finite loss or parameters); "
                << (fs::exists(manifest) ? "the last good checkpoint, " + manifest.string() + ", is kept"
                                         : std::string("no checkpoint was written yet"))
                << "\n";
      if (write_error) std::rethrow_exception(write_error);
      outcome.diverged = true;
      break;
    }
    const TrainerState& st = t.st;
    const CurveRow& row = st.curve.back();
    if (request.progress) {
      std::fprintf(stderr,
                   "iter %4d  env steps %9lld  agent steps/s %6.0f  episode reward %9.1f  "
                   "success %5.1f %%  collision %5.1f %%  kl %.4f clip %.2f ev %.2f epochs %d "
                   "std %.3f  start radius %.2f\n",
                   st.iteration, (long long)st.env_steps, st.agent_steps / std::max(1e-9, st.wall_time_s),
                   row.mean_episode_reward, 100.0 * row.success_rate, 100.0 * row.collision_rate,
                   update.approx_kl, update.clip_fraction, row.explained_variance, update.epochs_run,
                   torch::exp(t.net->log_std).mean().item<double>(), row.start_radius);
    }
    if (request.progress && st.iteration % 25 == 0) PrintTimeShares(t.phase_times);
    const bool last = st.env_steps >= request.env_steps;
    const bool checkpoint = last || st.iteration % config.checkpoint_every == 0;
    const bool snapshot = config.snapshot_every > 0 && st.iteration % config.snapshot_every == 0;
    if (checkpoint || snapshot) {
      io::NamedFiles files = checkpoint ? t.Files() : io::NamedFiles{};
      std::string curve = checkpoint ? CurveCsv(st.curve) : std::string();
      // policy.pt and a snapshot hold the checkpoint's model file, or the same bytes anew.
      std::string policy;
      for (const auto& [name, bytes] : files) {
        if (name == kCheckpointFiles[0]) policy = bytes;
      }
      if (policy.empty()) policy = SerializePolicy(t.net);
      const std::string snapshot_path =
          snapshot ? (fs::path(request.out_dir) / "snapshots" / ("policy_" + std::to_string(st.env_steps) + ".pt"))
                         .string()
                   : std::string();
      writer.Submit([&request, &policy_path, &curve_path, iteration = st.iteration, checkpoint, snapshot_path,
                     files = std::move(files), curve = std::move(curve), policy = std::move(policy)] {
        if (checkpoint) {
          Checkpoints(request.out_dir).Save(iteration, files);
          io::WriteFileAtomically(policy_path, policy);
          io::WriteFileAtomically(curve_path, curve);
        }
        if (!snapshot_path.empty()) {
          fs::create_directories(fs::path(snapshot_path).parent_path());
          io::WriteFileAtomically(snapshot_path, policy);
        }
      });
    }
  }
  writer.Finish();
  if (request.progress) PrintTimeShares(t.phase_times);
  outcome.env_steps = t.st.env_steps;
  outcome.agent_steps = t.st.agent_steps;
  outcome.iterations = t.st.iteration;
  outcome.wall_time_s = t.st.wall_time_s;
  outcome.policy_path = policy_path;
  return outcome;
}

}  // namespace vp::learning
