#include "learning/behaviour_cloning.h"

#include "core/demonstrations.h"
#include "learning/data_parallel.h"
#include "learning/policy_inference.h"

#include <chrono>
#include <numeric>

namespace vp::learning {

BcReport BehaviourClone(PolicyNet& net, const DemoSet& demos, const TrainConfig& config,
                        core::Rng* rng, bool update_normalizer) {
  const auto t0 = std::chrono::steady_clock::now();
  BcReport report;
  report.samples = static_cast<std::int64_t>(demos.size());
  if (demos.size() == 0) return report;
  if (update_normalizer) net->UpdateNormalizer(MakeBatch(demos.obs));
  const std::vector<torch::Tensor> params = net->parameters();
  ShardedAdam opt(params, torch::optim::AdamOptions(config.bc_learning_rate), config.threads);
  std::vector<int> order(demos.size());
  std::iota(order.begin(), order.end(), 0);
  const PolicyInputBuilder input_builder(net);  // the statistics do not move while fitting
  std::vector<PolicyInputs> inputs(std::max(config.threads, 1));
  for (int epoch = 0; epoch < config.bc_epochs; ++epoch) {
    rng->Shuffle(order.begin(), order.end());
    double sum = 0.0;
    std::int64_t count = 0;
    for (std::size_t lo = 0; lo < order.size(); lo += config.bc_minibatch) {
      const std::size_t hi = std::min(order.size(), lo + config.bc_minibatch);
      std::vector<int> rows(order.begin() + lo, order.begin() + hi);
      std::vector<float> target(3 * rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k) {
        std::copy(&demos.actions[3 * rows[k]], &demos.actions[3 * rows[k]] + 3, &target[3 * k]);
      }
      // Shards of the minibatch side by side (data_parallel.h), each loss its share of the mean.
      const ShardPlan plan(static_cast<std::int64_t>(rows.size()), config.threads);
      std::vector<double> losses(plan.count());
      std::vector<std::vector<torch::Tensor>> grads(plan.count());
      RunShards(plan.count(), [&](int k) {
        const std::int64_t b = plan.begin(k), e = plan.end(k);
        input_builder.Build(demos.obs, std::vector<int>(rows.begin() + b, rows.begin() + e), &inputs[k]);
        const torch::Tensor mean = net->Forward(inputs[k]).first;
        torch::Tensor loss = (mean - torch::from_blob(target.data() + 3 * b, {e - b, 3})).pow(2).sum(1).mean();
        losses[k] = loss.item<double>();
        if (plan.count() > 1) loss = loss * (double(e - b) / double(rows.size()));
        grads[k] = Gradients(loss, params);
      });
      opt.Step(grads, config.max_grad_norm * 10.0);
      for (int k = 0; k < plan.count(); ++k) sum += losses[k] * plan.size(k);
      count += rows.size();
    }
    const double mse = sum / std::max<std::int64_t>(count, 1);
    if (epoch == 0) report.first_loss = mse;
    report.last_loss = mse;
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

DaggerReport DaggerRound(const core::Model& model, PolicyNet& net, core::Controller* expert,
                         std::uint64_t seed, std::int64_t first, int count, double beta,
                         core::Rng* rng, DemoSet* data) {
  torch::NoGradGuard no_grad;
  DaggerReport report;
  const int num_uavs = model.config().num_uavs;
  const double a_max = model.config().a_max;
  core::ObservationOptions options;
  options.sensing_range = net->config().sensing_range;
  std::vector<core::Vec3> labels(num_uavs), actions(num_uavs);
  core::StepResult result;
  PolicyInference policy(net);
  std::vector<float> mean, value;
  for (std::int64_t episode = first; episode < first + count; ++episode) {
    core::EpisodeState state;
    core::ResetEpisode(model, seed, episode, &state);
    expert->BeginEpisode(model, state);
    while (!state.done) {
      for (core::Vec3& a : labels) a.setZero();
      expert->Act(model, state, nullptr, &labels);
      const int base = data->obs.num_agents;
      for (int i = 0; i < num_uavs; ++i) {
        if (state.uavs[i].active()) core::AppendAgentObservation(model, state, i, &data->obs, options);
      }
      std::vector<int> rows(data->obs.num_agents - base);
      std::iota(rows.begin(), rows.end(), base);
      policy.Forward(data->obs, rows, &mean, &value);
      const float* m = mean.data();
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const int i = data->obs.agent_uav[rows[r]];
        core::Vec3 label = labels[i];
        if (label.norm() > a_max) label *= a_max / label.norm();
        for (int d = 0; d < 3; ++d) data->actions.push_back(static_cast<float>(label[d]));
        core::Vec3 own(m[3 * r], m[3 * r + 1], m[3 * r + 2]);
        if (own.norm() > a_max) own *= a_max / own.norm();
        actions[i] = rng->Uniform() < beta ? label : own;
        ++report.samples;
      }
      core::Step(model, actions, &state, &result);
      ++report.env_steps;
    }
    expert->EndEpisode(model, state);
    for (const core::UavState& u : state.uavs) {
      ++report.missions;
      report.successes += u.status == core::UavStatus::kSuccess;
    }
  }
  return report;
}

}  // namespace vp::learning

namespace vp::learning {

DemoSet LoadDemoSet(const std::string& path, double sensing_range) {
  const core::Demonstrations demos = core::ReadDemonstrations(path);
  DemoSet out;
  out.obs.Clear();
  out.actions = demos.actions;
  // Keep the entities the policy would have seen: the observation's own rule on the recorded
  // surface distance.
  for (int a = 0; a < demos.obs.num_agents; ++a) {
    out.obs.agent_uav.push_back(demos.obs.agent_uav[a]);
    out.obs.ego.insert(out.obs.ego.end(), demos.obs.ego_of(a), demos.obs.ego_of(a) + core::kEgoFeatures);
    int kept = 0;
    for (int k = 0; k < demos.obs.num_entities(a); ++k) {
      const float* e = demos.obs.entity(a, k);
      if (!core::InSensingRange(e[core::entity_feature::kSurfaceDistance], sensing_range)) continue;
      out.obs.entities.insert(out.obs.entities.end(), e, e + core::kEntityFeatures);
      ++kept;
    }
    out.obs.entity_offset.push_back(out.obs.entity_offset.back() + kept);
    ++out.obs.num_agents;
  }
  return out;
}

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


}  // namespace vp::learning
