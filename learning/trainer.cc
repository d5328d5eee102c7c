#include "learning/trainer.h"

#include "base/atomic_file.h"
#include "base/manifested_directory.h"
#include "core/simulator.h"
#include "learning/behaviour_cloning.h"
#include "learning/checkpoint.h"
#include "learning/data_parallel.h"
#include "learning/fedavg.h"
#include "learning/policy_inference.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"
#include "learning/provenance.h"
#include "learning/rollout.h"

#include <nlohmann/json.hpp>

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <optional>

namespace vp::learning {
namespace {

namespace fs = std::filesystem;
using Clock = PhaseClock;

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

// The policy's provenance (provenance.h) after `env_steps` of this run's PPO.
nlohmann::json Provenance(const TrainConfig& c, const TrainRequest& r, const TrainerState& st) {
  nlohmann::json phases = st.earlier_phases;
  if (st.env_steps > 0) phases.push_back({{"kind", "ppo"}, {"env_steps", st.env_steps}});
  nlohmann::json drawn = nullptr;
  if (c.DrawsWorlds()) {
    drawn = {{"uavs", c.uavs_max > 0 ? nlohmann::json{c.uavs_min, c.uavs_max} : nlohmann::json("scenario")},
             {"nces", c.nces_max >= 0 ? nlohmann::json{c.nces_min, c.nces_max} : nlohmann::json("scenario")}};
  }
  return {{"schema_version", kProvenanceSchema},
          {"encoder", c.algo},
          {"recipe", r.recipe},
          {"phases", phases},
          {"training_worlds",
           {{"scenario", r.scenario}, {"seed", r.seed}, {"drawn", drawn}, {"curriculum_radius", c.curriculum_radius}}},
          {"seed", r.seed},
          {"commit", r.commit},
          {"init_policy", r.init_policy.empty() ? nlohmann::json() : nlohmann::json(r.init_policy)}};
}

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

}  // namespace

struct LocalTrainer::Impl {
  Impl(const TrainConfig& c, std::vector<TrainWorld> w, std::uint64_t seed)
      : config(c),
        worlds(std::move(w)),
        net((SetComputeThreads(1), torch::manual_seed(seed), PolicyNet(MakeNetConfig(c)))),
        opt(net->parameters(), torch::optim::AdamOptions(c.learning_rate).betas({c.adam_beta1, c.adam_beta2}),
            c.threads),
        critic_opt(net->critic_parameters(),
                   torch::optim::AdamOptions(c.learning_rate).betas({c.adam_beta1, c.adam_beta2}), c.threads),
        rng(core::DeriveSeed(seed, 0x7121A1)),
        t0(Clock::now()) {
    st.curriculum_radius = c.curriculum_radius;
    st.return_moments = kInitialReturnMoments;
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
      nlohmann::json demos = nlohmann::json::array();
      for (const TrainWorld& w : worlds) {
        if (!w.bc_demos.empty()) demos.push_back(w.bc_demos);
      }
      st.earlier_phases.push_back({{"kind", "bc"}, {"env_steps", 0}, {"expert", nullptr},
                                     {"demonstrations", demos}, {"samples", bc.samples},
                                     {"epochs", config.bc_epochs}});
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
    std::int64_t dagger_env_steps = 0;
    std::string expert_name;
    // The expert's action is taken with probability beta, halved every round.
    const double beta = std::ldexp(config.dagger_beta, -std::min(round, 1000));
    IterationReport report;
    double success = 0.0;
    int flown = 0;
    for (const TrainWorld& w : worlds) {
      const std::size_t before = data.size(), entities = data.obs.entities.size();
      if (w.expert) {
        const std::int64_t first = 1000000 + std::int64_t(round) * config.dagger_episodes;
        const DaggerReport d = config.DrawsWorlds() ? DaggerRoundInDrawnWorlds(w, first, beta)
                                             : DaggerRound(*w.model, net, w.expert, w.seed, first,
                                                           config.dagger_episodes, beta, &rng, &data);
        report.agent_steps += d.samples;
        dagger_env_steps += d.env_steps;
        expert_name = w.expert->name();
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
    // Consecutive rounds with one expert are one DAgger phase of the provenance.
    nlohmann::json& phases = st.earlier_phases;
    if (phases.empty() || phases.back().value("kind", "") != "dagger" || phases.back().value("expert", "") != expert_name) {
      phases.push_back({{"kind", "dagger"}, {"env_steps", 0}, {"expert", expert_name}, {"rounds", 0}});
    }
    phases.back()["env_steps"] = phases.back()["env_steps"].get<std::int64_t>() + dagger_env_steps;
    phases.back()["rounds"] = phases.back()["rounds"].get<int>() + 1;
    ++st.dagger_rounds;
    if (progress) {
      std::cerr << "dagger round " << round + 1 << ": beta " << beta << ", policy success "
                << 100.0 * report.success_rate << " %, " << report.agent_steps << " new samples, "
                << data.size() << " in all, action MSE " << bc.last_loss << ", "
                << std::chrono::duration<double>(Clock::now() - t0).count() << " s since start\n";
    }
    return report;
  }

  // A DAgger round whose episodes each draw their world as the rollouts do (at the scenario's
  // own starts), so the student is labelled in the densities it will be trained and judged in.
  DaggerReport DaggerRoundInDrawnWorlds(const TrainWorld& w, std::int64_t first, double beta) {
    DaggerReport all;
    for (std::int64_t episode = first; episode < first + config.dagger_episodes; ++episode) {
      const core::Model world = RolloutWorld(*w.model, w.seed, episode, /*start_radius=*/0.0);
      const DaggerReport d = DaggerRound(world, net, w.expert, w.seed, episode, 1, beta, &rng, &data);
      all.samples += d.samples;
      all.env_steps += d.env_steps;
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
    const bool drawn = config.DrawsWorlds();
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
    opt.SetLearningRate(lr);
    critic_opt.SetLearningRate(lr);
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

  TrainerParts Parts() { return {net, opt, critic_opt, rng, st, data}; }
  io::NamedFiles Files() { return CheckpointFiles(Parts()); }
  void Restore(const io::NamedFiles& files, const std::string& where) {
    RestoreCheckpoint(files, where, Parts());
    wall_before = st.wall_time_s;
    t0 = Clock::now();
  }

  TrainConfig config;
  std::vector<TrainWorld> worlds;
  PolicyNet net;
  ShardedAdam opt, critic_opt;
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

PolicyParameters LocalTrainer::Parameters() const { return FlatParameters(impl_->net); }

void LocalTrainer::SetParameters(const PolicyParameters& p) { SetFlatParameters(p, impl_->net); }

double LocalTrainer::ValidationSuccess(const core::Model& model, std::uint64_t seed, std::int64_t first,
                                       int count) {
  SetComputeThreads(1);  // config.threads are shards of one thread each (data_parallel.h)
  return MeanActionSuccess(model, impl_->net, seed, first, count);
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

TrainOutcome Train(const TrainConfig& config, const TrainRequest& request) {
  if (request.env_steps <= 0) {
    throw io::ConfigError("--steps: value " + std::to_string(request.env_steps) + " must be > 0");
  }
  const core::Model model = core::Model::Load(request.scenario);
  CheckDrawnWorldsFit(config, model);
  // A fresh run must not mix its curve, policy and checkpoints with another run's.
  io::PrepareRunDirectory(request.out_dir, request.resume, request.force,
                          {"checkpoint.json", "checkpoints", "checkpoint", "checkpoint.tmp",
                           "checkpoint.old", "policy.pt", "learning_curve.csv", "snapshots", "train_config.json"});
  if (request.resume && !fs::exists(fs::path(request.out_dir) / "checkpoint.json") &&
      fs::exists(fs::path(request.out_dir) / "checkpoint")) {
    throw io::ConfigError(request.out_dir + "/checkpoint: checkpoint: written by an older version "
                          "without a manifest; cannot be verified, start a new run");
  }
  if (config.dagger_rounds > 0 && !request.expert) {
    throw io::ConfigError("dagger_rounds: value " + std::to_string(config.dagger_rounds) +
                          " needs an expert controller (--expert)");
  }
  // The configuration the run trains with, every key (defaults included), from the table.
  if (!request.resume || !fs::exists(fs::path(request.out_dir) / "train_config.json")) {
    io::WriteFileAtomically((fs::path(request.out_dir) / "train_config.json").string(),
                            io::ParamsJson(TrainParams(), config).dump(2) + "\n");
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
    if (!request.init_policy.empty()) {
      t.CopyFrom(request.init_policy);
      const nlohmann::json init = ReadProvenance(request.init_policy);
      if (init.is_object() && init.contains("phases")) t.st.earlier_phases = init["phases"];
    }
    t.WarmStart(/*progress=*/true);
    t.data = DemoSet();  // PPO does not use it: give the memory back
  }

  const std::string policy_path = request.out_dir + "/policy.pt";
  const std::string curve_path = request.out_dir + "/learning_curve.csv";
  TrainOutcome outcome;
  Rollout r;  // cleared each iteration, its buffers reused
  while (t.st.env_steps < request.env_steps) {
    r.Clear();
    PpoStats update;
    if (!t.Iterate(request.env_steps, &update, &r)) {
      // Name a checkpoint only if one exists (from this run or the one it resumed).
      const fs::path manifest = fs::path(request.out_dir) / "checkpoint.json";
      std::cerr << "error: " << request.out_dir << ": training: diverged at iteration "
                << t.st.iteration << " (non-finite loss or parameters); "
                << (fs::exists(manifest) ? "the last good checkpoint, " + manifest.string() + ", is kept"
                                         : std::string("no checkpoint was written yet"))
                << "\n";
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
    if (checkpoint || snapshot) t.net->SetProvenance(Provenance(config, request, st).dump());
    if (checkpoint) {
      const io::NamedFiles files = t.Files();
      Checkpoints(request.out_dir).Save(st.iteration, files);
      // policy.pt is the checkpoint's model file.
      for (const auto& [name, bytes] : files) {
        if (name == kCheckpointModelFile) io::WriteFileAtomically(policy_path, bytes);
      }
      io::WriteFileAtomically(curve_path, CurveCsv(st.curve));
    }
    if (snapshot) {
      const fs::path path = fs::path(request.out_dir) / "snapshots" / ("policy_" + std::to_string(st.env_steps) + ".pt");
      fs::create_directories(path.parent_path());
      io::WriteFileAtomically(path.string(), SerializePolicy(t.net));
    }
  }
  if (request.progress) PrintTimeShares(t.phase_times);
  outcome.env_steps = t.st.env_steps;
  outcome.agent_steps = t.st.agent_steps;
  outcome.iterations = t.st.iteration;
  outcome.wall_time_s = t.st.wall_time_s;
  outcome.policy_path = policy_path;
  return outcome;
}

}  // namespace vp::learning
