#include "learning/behaviour_cloning.h"

#include "core/demonstrations.h"

#include <chrono>
#include <numeric>

namespace vp::learning {

BcReport BehaviourClone(PolicyNet& net, const DemoSet& demos, const TrainConfig& config,
                        core::Rng* rng) {
  const auto t0 = std::chrono::steady_clock::now();
  BcReport report;
  report.samples = static_cast<std::int64_t>(demos.size());
  if (demos.size() == 0) return report;
  net->UpdateNormalizer(MakeBatch(demos.obs));
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(config.bc_learning_rate));
  std::vector<int> order(demos.size());
  std::iota(order.begin(), order.end(), 0);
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
      const torch::Tensor mean = net->Forward(MakeBatch(demos.obs, rows)).first;
      const torch::Tensor loss =
          (mean - torch::from_blob(target.data(), {static_cast<std::int64_t>(rows.size()), 3})).pow(2).sum(1).mean();
      opt.zero_grad();
      loss.backward();
      torch::nn::utils::clip_grad_norm_(net->parameters(), config.max_grad_norm * 10.0);
      opt.step();
      sum += loss.item<double>() * rows.size();
      count += rows.size();
    }
    const double mse = sum / std::max<std::int64_t>(count, 1);
    if (epoch == 0) report.first_loss = mse;
    report.last_loss = mse;
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

BcReport BehaviourClone(PolicyNet& net, const std::string& demos_path, const TrainConfig& config,
                        core::Rng* rng) {
  return BehaviourClone(net, LoadDemoSet(demos_path, net->config().sensing_range), config, rng);
}

}  // namespace vp::learning

namespace vp::learning {

DemoSet LoadDemoSet(const std::string& path, double sensing_range) {
  const core::Demonstrations demos = core::ReadDemonstrations(path);
  DemoSet out;
  out.obs.Clear();
  out.actions = demos.actions;
  // Keep the entities the policy would have seen (feature 14 is the surface distance).
  for (int a = 0; a < demos.obs.num_agents; ++a) {
    out.obs.agent_uav.push_back(demos.obs.agent_uav[a]);
    out.obs.ego.insert(out.obs.ego.end(), demos.obs.ego_of(a), demos.obs.ego_of(a) + core::kEgoFeatures);
    int kept = 0;
    for (int k = 0; k < demos.obs.num_entities(a); ++k) {
      const float* e = demos.obs.entity(a, k);
      if (e[14] > sensing_range) continue;
      out.obs.entities.insert(out.obs.entities.end(), e, e + core::kEntityFeatures);
      ++kept;
    }
    out.obs.entity_offset.push_back(out.obs.entity_offset.back() + kept);
    ++out.obs.num_agents;
  }
  return out;
}

}  // namespace vp::learning
