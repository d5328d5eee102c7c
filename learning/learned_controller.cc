#include "learning/learned_controller.h"

#include "learning/policy_inference.h"
#include "learning/provenance.h"
#include "learning/policy_net.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace vp::learning {
namespace {

class LearnedController : public core::Controller {
 public:
  LearnedController(std::string name, PolicyNet net) : name_(std::move(name)), policy_(net) {
    options_.sensing_range = net->config().sensing_range;
    const std::string text = net->provenance();
    if (!text.empty()) provenance_ = nlohmann::json::parse(text);
    label_ = PolicyLabel(provenance_, net->config().encoder == EncoderKind::kNno ? "nno" : "dream");
  }

  std::string name() const override { return name_; }
  /// The range the policy was trained with, whatever the scenario's `sensing_range` says
  /// (core::ObservationOptions).
  double SensingRange(const core::Model&) const override { return *options_.sensing_range; }
  /// Decentralised execution: every UAV runs the policy on its own observation, which holds the
  /// other entities as last heard over the edge link (core::AppendAgentObservation).
  core::Placement placement() const override { return core::Placement::kOnboard; }
  std::string Information(const core::Model&) const override {
    std::ostringstream s;
    s << "local sensing " << *options_.sensing_range << " m";
    return s.str();
  }

  void Act(const core::Model& model, const core::EpisodeState& state, const core::Observation*,
           std::vector<core::Vec3>* actions) override {
    // The policy's own sensing range (it may differ from the scenario's).
    const auto t0 = std::chrono::steady_clock::now();
    obs_.Clear();
    for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
      if (state.uavs[i].active()) core::AppendAgentObservation(model, state, i, &obs_, options_);
    }
    if (obs_.num_agents == 0) return;
    policy_.Forward(obs_, &mean_, &value_);
    const float* m = mean_.data();
    const double a_max = model.config().a_max;
    for (int a = 0; a < obs_.num_agents; ++a) {
      core::Vec3 cmd(m[3 * a], m[3 * a + 1], m[3 * a + 2]);
      const double n = cmd.norm();
      if (n > a_max) cmd *= a_max / n;  // the same projection as in training
      (*actions)[obs_.agent_uav[a]] = cmd;
    }
    latencies_us_.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
        obs_.num_agents);
  }

  void WriteStats(nlohmann::json* stats) const override {
    // What the row is (provenance.h): "DREAM, PPO from scratch", "NNO, imitation of ...".
    (*stats)["policy_label"] = label_;
    (*stats)["policy_provenance"] = provenance_;
    std::vector<double> v = latencies_us_;
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    auto q = [&](double p) { return v[static_cast<std::size_t>(p * (v.size() - 1))]; };
    (*stats)["inference_us_per_uav"] = {{"p50", q(0.5)}, {"p99", q(0.99)}, {"max", v.back()}};
    (*stats)["policy_sensing_range_m"] = *options_.sensing_range;
  }

 private:
  std::string name_;
  nlohmann::json provenance_;  // null: the file has none
  std::string label_;
  PolicyInference policy_;  // the policy's forward pass (the LibTorch net's bits)
  std::vector<float> mean_, value_;
  core::ObservationOptions options_;
  core::Observation obs_;
  std::vector<double> latencies_us_;
};

}  // namespace

std::unique_ptr<core::Controller> MakeLearnedController(const std::string& name, int threads) {
  const auto colon = name.find(':');
  if (colon == std::string::npos) return nullptr;
  const std::string kind = name.substr(0, colon);
  EncoderKind expected;
  if (kind == "dream") {
    expected = EncoderKind::kDeepSet;
  } else if (kind == "nno") {
    expected = EncoderKind::kNno;
  } else {
    return nullptr;
  }
  SetComputeThreads(threads);
  PolicyNet net = LoadPolicy(name.substr(colon + 1), &expected);
  return std::make_unique<LearnedController>(name, std::move(net));
}

void AddLearnedControllers(core::ControllerRegistry* registry) {
  auto make = [](const std::string& name, const core::Model&) { return MakeLearnedController(name); };
  registry->Add({"dream:", "dream:<policy file>", "DeepSet PPO policy (DREAM) from a policy file", make});
  registry->Add({"nno:", "nno:<policy file>", "nearest-neighbour-observation PPO policy (NNO)", make});
}

}  // namespace vp::learning
