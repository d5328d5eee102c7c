#include "learning/rollout.h"

#include "core/simulator.h"
#include "core/vector_env.h"
#include "learning/data_parallel.h"
#include "learning/policy_inference.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <utility>

namespace vp::learning {
namespace {

using Clock = PhaseClock;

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

}  // namespace

void ProjectAction(float* a, double a_max) {
  const double n = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
  if (n > a_max) {
    const float s = static_cast<float>(a_max / n);
    a[0] *= s, a[1] *= s, a[2] *= s;
  }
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
      ProjectAction(a, model.config().a_max);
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

double MeanActionSuccess(const core::Model& model, PolicyNet& net, std::uint64_t seed, std::int64_t first,
                         int count) {
  torch::NoGradGuard no_grad;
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
          ProjectAction(a, model.config().a_max);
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


}  // namespace vp::learning
