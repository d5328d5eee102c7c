#include "learning/train_config.h"

#include "base/config_reader.h"

#include <limits>
#include <string>

namespace vp::learning {
namespace {

using io::kNoBound;
using K = io::ParamKind;
using Param = io::Param<TrainConfig>;

template <typename T>
Param Real(const char* name, const char* unit, double lo, bool lo_open, double hi, bool hi_open,
           T TrainConfig::*member, const char* doc, std::string rule = "") {
  return io::Field(name, K::kReal, unit, lo, lo_open, hi, hi_open, member, doc, std::move(rule));
}
Param Int(const char* name, double lo, double hi, int TrainConfig::*member, const char* doc) {
  return io::Field(name, K::kInt, "", lo, false, hi, false, member, doc);
}
Param Bool(const char* name, bool TrainConfig::*member, const char* doc) {
  return io::Field(name, K::kBool, "", 0, false, 0, false, member, doc);
}
Param Words(const char* name, std::vector<std::string> words, std::string TrainConfig::*member, const char* doc) {
  return io::Choice<TrainConfig>(
      name, std::move(words), doc, [member](const TrainConfig& c) { return nlohmann::json(c.*member); },
      [member](TrainConfig* c, const nlohmann::json& v) { c->*member = v.get<std::string>(); });
}
// A rule across keys: `ok` or the phrase of the violation.
Param With(Param p, std::function<std::string(const TrainConfig&)> also) {
  p.also = std::move(also);
  return p;
}
std::string Text(double v) { return io::NumberText(v); }

}  // namespace

const std::vector<Param>& TrainParams() {
  static const std::vector<Param> params = {
      // Network.
      Words("algo", {"dream", "nno"}, &TrainConfig::algo, "encoder: DeepSet (DREAM) or nearest neighbours (NNO)"),
      Words("pooling", {"mean", "sum", "max"}, &TrainConfig::pooling, "DeepSet pooling over the entities"),
      Int("nno_k", 1, 64, &TrainConfig::nno_k, "NNO: nearest entities kept"),
      Real("sensing_range", "m", 0.0, true, kNoBound, true, &TrainConfig::sensing_range,
           "observation range used in training, stored in the policy file"),
      Int("hidden1", 1, 4096, &TrainConfig::hidden1, "width of the first hidden layer of actor and critic"),
      Int("hidden2", 1, 4096, &TrainConfig::hidden2, "width of the second hidden layer"),
      Int("embedding", 1, 1024, &TrainConfig::embedding, "DeepSet: width of the pooled entity embedding"),
      With(Real("init_log_std", "", -kNoBound, false, kNoBound, false, &TrainConfig::init_log_std,
                "initial state-independent log standard deviation of the Gaussian policy"),
           [](const TrainConfig& c) {
             // Bounds that contradict each other are log_std_min's error.
             return c.log_std_min < c.log_std_max && (c.init_log_std < c.log_std_min || c.init_log_std > c.log_std_max)
                        ? std::string("must lie within [log_std_min, log_std_max]")
                        : std::string();
           }),
      Bool("canonical_frame", &TrainConfig::canonical_frame,
           "observe and act in the destination's quadrant frame (NetConfig::canonical_frame)"),
      With(Bool("nno_presence", &TrainConfig::nno_presence, "NNO: a presence flag per entity slot"),
           [](const TrainConfig& c) {
             return c.nno_presence && c.algo != "nno" ? std::string("needs algo nno") : std::string();
           }),
      // PPO.
      Int("episodes_per_iteration", 1, 100000, &TrainConfig::episodes_per_iteration,
          "a rollout is this many complete episodes"),
      Int("epochs", 1, 1000, &TrainConfig::epochs, "PPO epochs per rollout"),
      Int("minibatch", 1, 1 << 20, &TrainConfig::minibatch, "agent samples per gradient step (Table I)"),
      Real("learning_rate", "", 0.0, true, kNoBound, true, &TrainConfig::learning_rate, "Adam's step size (Table I)"),
      // Adam divides by 1 - beta^t: beta = 1 is a division by zero, beta > 1 a sign flip.
      Real("adam_beta1", "", 0.0, false, 1.0, true, &TrainConfig::adam_beta1, "Adam's beta1 (Table I)"),
      Real("adam_beta2", "", 0.0, false, 1.0, true, &TrainConfig::adam_beta2, "Adam's beta2 (Table I)"),
      Real("gamma", "", 0.0, false, 1.0, false, &TrainConfig::gamma, "discount (Table I)"),
      Real("gae_lambda", "", 0.0, false, 1.0, false, &TrainConfig::gae_lambda, "GAE's lambda"),
      Real("clip", "", 0.0, true, kNoBound, true, &TrainConfig::clip, "PPO's ratio clip (Table I)"),
      Real("entropy_coef", "", 0.0, false, kNoBound, true, &TrainConfig::entropy_coef,
           "weight of the entropy bonus (Table I)"),
      Real("value_coef", "", 0.0, false, kNoBound, true, &TrainConfig::value_coef, "weight of the value loss"),
      Real("max_grad_norm", "", 0.0, true, std::numeric_limits<float>::max(), false, &TrainConfig::max_grad_norm,
           "global gradient norm clip", "must be > 0 and a float's range (clip_grad_norm_ takes it as a float)"),
      Real("reward_scale", "", 0.0, true, kNoBound, true, &TrainConfig::reward_scale,
           "rewards are multiplied by this for learning only"),
      Bool("normalize_returns", &TrainConfig::normalize_returns,
           "then divide rewards by the running std of the discounted return (SB3's VecNormalize)"),
      Real("reward_clip", "", 0.0, true, kNoBound, true, &TrainConfig::reward_clip,
           "normalised rewards are clipped to +-this"),
      Bool("bootstrap_timeouts", &TrainConfig::bootstrap_timeouts,
           "bootstrap missions cut by the horizon with the critic's value (else terminal)"),
      Real("value_clip", "", 0.0, false, kNoBound, true, &TrainConfig::value_clip,
           "clip the value change to +-this per update (0: off)"),
      Real("target_kl", "", 0.0, false, kNoBound, true, &TrainConfig::target_kl,
           "stop an update after an epoch whose mean approx KL exceeds this, or at a minibatch "
           "above 1.5x it (0: never)"),
      Words("lr_schedule", {"constant", "linear"}, &TrainConfig::lr_schedule,
            "learning rate constant, or linear down to lr_final_fraction of it over the schedule"),
      Real("lr_final_fraction", "", 0.0, false, 1.0, false, &TrainConfig::lr_final_fraction,
           "final learning rate of the linear schedule, as a fraction"),
      Real("entropy_final_fraction", "", 0.0, false, 1.0, false, &TrainConfig::entropy_final_fraction,
           "entropy bonus linear down to this fraction over the schedule (1: constant)"),
      io::Field("schedule_steps", K::kInt64, "env steps", 0, false, kNoBound, true, &TrainConfig::schedule_steps,
                "env steps over which the linear schedules run (0: the --steps budget)"),
      With(Real("log_std_min", "", -20.0, false, 5.0, false, &TrainConfig::log_std_min,
                "lower bound of the log standard deviation, kept after every step"),
           [](const TrainConfig& c) {
             return c.log_std_min < c.log_std_max ? std::string() : "must be below log_std_max " + Text(c.log_std_max);
           }),
      Real("log_std_max", "", -20.0, false, 5.0, false, &TrainConfig::log_std_max,
           "upper bound of the log standard deviation"),
      Int("threads", 1, 256, &TrainConfig::threads,
          "cores: rollouts and minibatch gradients are split into this many shards of one thread "
          "each; results depend on it, not on timing"),
      Int("critic_warmup_iterations", 0, 1000000, &TrainConfig::critic_warmup_iterations,
          "first PPO iterations in which only the critic learns"),
      Bool("freeze_normalizer", &TrainConfig::freeze_normalizer,
           "keep the input normalisation fixed during PPO (after a warm start)"),
      // Files.
      Int("checkpoint_every", 1, 1000000, &TrainConfig::checkpoint_every, "iterations between checkpoints"),
      Int("snapshot_every", 0, 1000000, &TrainConfig::snapshot_every,
          "every this many iterations also keep snapshots/policy_<env steps>.pt (0: never)"),
      // Imitation.
      Int("bc_epochs", 0, 100000, &TrainConfig::bc_epochs, "behaviour cloning passes over the demonstrations"),
      Int("bc_minibatch", 1, 1 << 20, &TrainConfig::bc_minibatch, "samples per behaviour cloning step"),
      Real("bc_learning_rate", "", 0.0, true, kNoBound, true, &TrainConfig::bc_learning_rate,
           "behaviour cloning's Adam step size"),
      Int("dagger_rounds", 0, 1000, &TrainConfig::dagger_rounds,
          "DAgger rounds after the warm start (needs an expert controller)"),
      Int("dagger_episodes", 1, 1000000, &TrainConfig::dagger_episodes, "episodes flown per DAgger round"),
      Int("dagger_epochs", 1, 1000, &TrainConfig::dagger_epochs, "refit epochs over all data after each round"),
      Real("dagger_beta", "", 0.0, false, 1.0, false, &TrainConfig::dagger_beta,
           "probability of applying the expert's action in round 1, halved every round"),
      // Curriculum.
      Real("curriculum_radius", "m", 0.0, false, kNoBound, true, &TrainConfig::curriculum_radius,
           "reverse curriculum: UAVs start within this radius of their destination (0: off)"),
      With(Real("curriculum_growth", "", 0.0, true, kNoBound, true, &TrainConfig::curriculum_growth,
                "the radius grows by this factor after an iteration reaching curriculum_success"),
           [](const TrainConfig& c) {
             return c.curriculum_radius > 0.0 && !(c.curriculum_growth > 1.0) ? std::string("must exceed 1")
                                                                               : std::string();
           }),
      Real("curriculum_success", "", 0.0, false, 1.0, false, &TrainConfig::curriculum_success,
           "success rate of an iteration that grows the radius"),
      Real("curriculum_full_radius", "m", 0.0, true, kNoBound, true, &TrainConfig::curriculum_full_radius,
           "past this radius the rollouts fly the scenario's own missions"),
      Real("curriculum_keep", "", 0.0, false, 1.0, false, &TrainConfig::curriculum_keep,
           "after the curriculum, this fraction of episodes still starts within the full radius"),
      // Drawn worlds.
      With(Int("uavs_min", 0, 1000, &TrainConfig::uavs_min, "drawn worlds: fewest UAVs of an episode"),
           [](const TrainConfig& c) {
             return c.uavs_max > 0 && !(1 <= c.uavs_min && c.uavs_min <= c.uavs_max)
                        ? "must be in [1, uavs_max " + std::to_string(c.uavs_max) + "]"
                        : std::string();
           }),
      Int("uavs_max", 0, 1000, &TrainConfig::uavs_max, "drawn worlds: most UAVs (0: the scenario's count)"),
      With(Int("nces_min", -1, 1000, &TrainConfig::nces_min, "drawn worlds: fewest NCEs of an episode"),
           [](const TrainConfig& c) {
             return c.nces_max >= 0 && !(0 <= c.nces_min && c.nces_min <= c.nces_max)
                        ? "must be in [0, nces_max " + std::to_string(c.nces_max) + "]"
                        : std::string();
           }),
      Int("nces_max", -1, 1000, &TrainConfig::nces_max, "drawn worlds: most NCEs (-1: the scenario's count)"),
  };
  return params;
}

void ValidateTrainConfig(const TrainConfig& config) { io::CheckParams(TrainParams(), config); }

TrainConfig LoadTrainConfig(const std::string& path) {
  io::MapReader top(io::LoadYamlFile(path), path);
  TrainConfig c;
  io::ReadParams(TrainParams(), &top, &c);
  top.Finish();
  try {
    ValidateTrainConfig(c);
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(path + ": " + e.what());
  }
  return c;
}

void CheckDrawnWorldsFit(const TrainConfig& config, const core::Model& model) {
  if (!config.DrawsWorlds()) return;
  core::ScenarioConfig largest = model.config();
  if (config.uavs_max > 0) largest.num_uavs = config.uavs_max;
  if (config.nces_max >= 0) largest.num_nces = config.nces_max;
  try {
    core::Model check(std::move(largest), model.structure());
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(std::string("uavs_max/nces_max: ") + e.what());
  }
}

}  // namespace vp::learning
