// The PPO pieces checked by hand on tiny batches: KL estimate and early stop, value clipping,
// return-spread reward scaling, timeout bootstrapping, explained variance, and the minibatch
// split over threads (data_parallel.h).

#include "base/rng.h"
#include "learning/data_parallel.h"
#include "learning/policy_net.h"
#include "learning/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace vp::learning {
namespace {

TEST(PpoLossTest, ApproxKlIsTheNonNegativeEstimatorOnAHandExample) {
  // log r = +-0.5: mean((r - 1) - log r) = cosh(0.5) - 1.
  const torch::Tensor logp = torch::tensor({0.5f, -0.5f}), logp_old = torch::zeros({2});
  const torch::Tensor zeros = torch::zeros({2});
  const PpoLoss l = ComputePpoLoss(logp, logp_old, zeros, zeros, zeros, torch::zeros({3}), 0.2, 0.5, 0.0);
  EXPECT_NEAR(l.approx_kl.item<double>(), std::cosh(0.5) - 1.0, 1e-6);
}

TEST(PpoLossTest, ValueClippingTakesTheLargerError) {
  // Old value 1, new 2, return 2: plain error 0; clipped new value 1 + 0.5 = 1.5, error 0.25.
  const torch::Tensor z = torch::zeros({1});
  const torch::Tensor value = torch::tensor({2.0f}), ret = torch::tensor({2.0f}), old = torch::tensor({1.0f});
  EXPECT_NEAR(ComputePpoLoss(z, z, z, value, ret, torch::zeros({3}), 0.2, 1.0, 0.0, old, 0.5).value.item<double>(),
              0.25, 1e-6);
  EXPECT_NEAR(ComputePpoLoss(z, z, z, value, ret, torch::zeros({3}), 0.2, 1.0, 0.0, old, 0.0).value.item<double>(),
              0.0, 1e-6);
}

TEST(GaeTest, AChainCutByTheHorizonIsBootstrapped) {
  // Two steps, not done, the state after the second is worth 2; gamma 0.9, lambda 1.
  // delta1 = 1 + 0.9 * 2 - 0.5 = 2.3; delta0 = 1 + 0.9 * 0.5 - 0.5 = 0.95; A0 = 0.95 + 0.9 * 2.3.
  const std::vector<float> r = {1, 1}, v = {0.5f, 0.5f}, boot = {0, 2};
  const std::vector<std::uint8_t> done = {0, 0};
  const std::vector<int> next = {1, -1};
  std::vector<float> adv, ret;
  ComputeGae(r, v, done, next, 0.9, 1.0, &adv, &ret, &boot);
  EXPECT_NEAR(adv[1], 2.3, 1e-6);
  EXPECT_NEAR(adv[0], 3.02, 1e-6);
  // A mission that ended (done) is never bootstrapped, whatever the vector holds.
  const std::vector<std::uint8_t> ended = {0, 1};
  ComputeGae(r, v, ended, next, 0.9, 1.0, &adv, &ret, &boot);
  EXPECT_NEAR(adv[1], 0.5, 1e-6);
}

// A rollout flown in two parts and appended equals the two as one: chains keep pointing at
// their own samples, each agent row keeps its entities.
TEST(AppendRolloutTest, ChainsAndEntitiesFollowTheirSamples) {
  auto part = [](float tag, int entities_of_first) {
    Rollout r;
    r.obs.Clear();
    for (int a = 0; a < 2; ++a) {
      ++r.obs.num_agents;
      r.obs.agent_uav.push_back(a);
      r.obs.ego.insert(r.obs.ego.end(), core::kEgoFeatures, tag + a);
      const int n = a == 0 ? entities_of_first : 1;
      r.obs.entities.insert(r.obs.entities.end(), n * core::kEntityFeatures, tag + a);
      r.obs.entity_offset.push_back(r.obs.entity_offset.back() + n);
      r.actions.insert(r.actions.end(), 3, tag);
      r.logp.push_back(tag);
      r.value.push_back(tag);
      r.reward.push_back(tag);
      r.done.push_back(a);
      r.bootstrap.push_back(0.0f);
    }
    r.next = {1, -1};
    r.episode_reward = {tag};
    r.missions = 2, r.successes = 1, r.env_steps = 5;
    return r;
  };
  Rollout all;
  AppendRollout(part(10.0f, 2), &all);
  AppendRollout(part(20.0f, 0), &all);
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all.next, (std::vector<int>{1, -1, 3, -1}));
  EXPECT_EQ(all.obs.num_agents, 4);
  EXPECT_EQ(all.obs.entity_offset, (std::vector<int>{0, 2, 3, 3, 4}));
  EXPECT_EQ(*all.obs.entity(1, 0), 11.0f);
  EXPECT_EQ(*all.obs.entity(3, 0), 21.0f);
  EXPECT_EQ(*all.obs.ego_of(2), 20.0f);
  EXPECT_EQ(all.episode_reward, (std::vector<double>{10.0, 20.0}));
  EXPECT_EQ(all.missions, 4);
  EXPECT_EQ(all.successes, 2);
  EXPECT_EQ(all.env_steps, 10);
  EXPECT_EQ(all.actions.size(), 12u);
}

TEST(RewardScalingTest, RewardsAreDividedByTheSpreadOfTheDiscountedReturn) {
  // Samples A0, B0, A1 (A's chain 0 -> 2), rewards 1, 4, 2, gamma 0.5: returns 1, 4, 2 + 0.5.
  // Batch mean 2.5, variance 1.5, merged with the prior (mean 0, var 1, count 1e-4):
  // var = (1e-4 * 1 + 3 * 1.5 + 2.5^2 * 1e-4 * 3 / 3.0001) / 3.0001.
  Rollout r;
  r.reward = {1, 4, 2};
  r.next = {2, -1, -1};
  io::Moments m = kInitialReturnMoments;
  ScaleRewardsByReturnSpread(0.5, 1.0, &m, &r);
  const double var = (1e-4 + 4.5 + 6.25 * 1e-4 * 3.0 / 3.0001) / 3.0001;
  const double scale = 1.0 / std::sqrt(var + 1e-8);
  EXPECT_NEAR(m.var, var, 1e-9);
  EXPECT_NEAR(r.reward[0], 1.0 * scale, 1e-6);
  EXPECT_NEAR(r.reward[1], 1.0, 1e-7);  // 4 * scale = 3.27, clipped to 1
  EXPECT_NEAR(r.reward[2], 1.0, 1e-7);  // 2 * scale = 1.63, clipped
}

TEST(ExplainedVarianceTest, PerfectConstantAndWorse) {
  const std::vector<float> ret = {1, 2, 3, 4};
  EXPECT_NEAR(ExplainedVariance(ret, ret), 1.0, 1e-9);
  EXPECT_NEAR(ExplainedVariance({2.5f, 2.5f, 2.5f, 2.5f}, ret), 0.0, 1e-9);
  EXPECT_LT(ExplainedVariance({4, 3, 2, 1}, ret), 0.0);
}

// A rollout of random observations and actions whose old log-probabilities are the net's own.
Rollout RandomRollout(PolicyNet& net, int n, std::uint64_t seed) {
  core::Rng rng(seed);
  Rollout r;
  r.obs.Clear();
  for (int a = 0; a < n; ++a) {
    r.obs.agent_uav.push_back(0);
    for (int f = 0; f < core::kEgoFeatures; ++f) r.obs.ego.push_back(static_cast<float>(rng.Uniform(-2, 2)));
    for (int k = 0; k < 2 * core::kEntityFeatures; ++k) r.obs.entities.push_back(static_cast<float>(rng.Uniform(-2, 2)));
    r.obs.entity_offset.push_back(r.obs.entity_offset.back() + 2);
    ++r.obs.num_agents;
    for (int d = 0; d < 3; ++d) r.actions.push_back(static_cast<float>(rng.Normal()));
    r.advantage.push_back(static_cast<float>(rng.Normal()));
    r.returns.push_back(static_cast<float>(rng.Normal()));
  }
  torch::NoGradGuard no_grad;
  auto [mean, value] = net->Forward(MakeBatch(r.obs));
  const torch::Tensor lp = GaussianLogProb(torch::from_blob(r.actions.data(), {n, 3}), mean, net->log_std).contiguous();
  r.logp.assign(lp.data_ptr<float>(), lp.data_ptr<float>() + n);
  const torch::Tensor v = value.contiguous();
  r.value.assign(v.data_ptr<float>(), v.data_ptr<float>() + n);
  return r;
}

struct UpdateRun {
  PpoStats stats;
  double log_std;
};

UpdateRun RunUpdate(double target_kl, double lr, double log_std_max = 2.0) {
  torch::manual_seed(3);
  NetConfig c;
  c.hidden1 = c.hidden2 = 16;
  PolicyNet net(c);
  Rollout r = RandomRollout(net, 64, 9);
  ShardedAdam opt(net->parameters(), torch::optim::AdamOptions(lr), 1);
  ShardedAdam critic_opt(net->critic_parameters(), torch::optim::AdamOptions(lr), 1);
  PpoSettings s;
  s.epochs = 3;
  s.minibatch = 16;  // 4 minibatches per epoch
  s.target_kl = target_kl;
  s.entropy_coef = 1.0;  // pushes log std up every step
  s.log_std_max = log_std_max;
  core::Rng rng(4);
  return {PpoUpdate(net, opt, critic_opt, r, s, &rng), net->log_std.max().item<double>()};
}

TEST(PpoUpdateTest, WithoutATargetKlEveryEpochRuns) {
  const UpdateRun run = RunUpdate(0.0, 1e-2);
  EXPECT_EQ(run.stats.epochs_run, 3);
  EXPECT_EQ(run.stats.minibatches, 12);
  EXPECT_FALSE(run.stats.stopped_early);
  EXPECT_GT(run.stats.approx_kl, 1e-3);  // the steps are large: the early stop below must bite
}

TEST(PpoUpdateTest, StopsAtTheFirstMinibatchPastOneAndAHalfTargets) {
  // The first minibatch sees the policy the samples came from (KL ~ 0 < 1.5 target); after
  // one step of learning rate 1e-2 the KL is far above 1.5e-4: stop after the second.
  const UpdateRun run = RunUpdate(1e-4, 1e-2);
  EXPECT_TRUE(run.stats.stopped_early);
  EXPECT_EQ(run.stats.epochs_run, 1);
  EXPECT_EQ(run.stats.minibatches, 2);
}

TEST(PpoUpdateTest, LogStdStaysWithinItsBound) {
  EXPECT_GT(RunUpdate(0.0, 1e-1).log_std, 0.0);
  EXPECT_LE(RunUpdate(0.0, 1e-1, -0.4).log_std, -0.4 + 1e-7);
}

TEST(ShardPlanTest, ContiguousNearEqualPartsNeverEmpty) {
  const ShardPlan plan(10, 3);
  ASSERT_EQ(plan.count(), 3);
  EXPECT_EQ(plan.begin(0), 0);
  EXPECT_EQ(plan.size(0), 4);  // the first 10 % 3 parts take one row more
  EXPECT_EQ(plan.begin(1), 4);
  EXPECT_EQ(plan.size(1), 3);
  EXPECT_EQ(plan.end(2), 10);
  EXPECT_EQ(ShardPlan(1, 4).count(), 1);  // never more parts than rows
  EXPECT_EQ(ShardPlan(0, 2).count(), 1);
  EXPECT_EQ(ShardPlan(0, 2).size(0), 0);
}

// A shard's own RunShards runs its shards in turn on its thread; every shard runs once, in
// the pool's threads or not, and exceptions still come back to the caller.
TEST(RunShardsTest, NestedCallsRunEveryShardOnce) {
  std::vector<int> runs(6, 0);
  for (int round = 0; round < 3; ++round) {
    RunShards(2, [&](int k) { RunShards(3, [&](int j) { ++runs[3 * k + j]; }); });
  }
  EXPECT_EQ(runs, std::vector<int>(6, 3));
  EXPECT_THROW(RunShards(2, [](int k) {
                 if (k == 1) throw std::runtime_error("shard 1");
               }),
               std::runtime_error);
  int after = 0;
  RunShards(2, [&](int k) {
    if (k == 1) after = 1;
  });
  EXPECT_EQ(after, 1);  // the pool still works after an exception
}

// Every parameter after `epochs` PPO epochs over `samples` samples with the minibatches split
// into `shards` threads.
std::vector<torch::Tensor> ParametersAfterUpdate(int shards, bool critic_only, int samples = 96, int epochs = 1) {
  torch::manual_seed(5);
  NetConfig c;
  c.hidden1 = c.hidden2 = 32;
  PolicyNet net(c);
  Rollout r = RandomRollout(net, samples, 11);
  ShardedAdam opt(net->parameters(), torch::optim::AdamOptions(1e-2), 1);
  ShardedAdam critic_opt(net->critic_parameters(), torch::optim::AdamOptions(1e-2), 1);
  PpoSettings s;
  s.epochs = epochs;
  s.minibatch = 32;
  s.shards = shards;
  s.critic_only = critic_only;
  core::Rng rng(6);
  PpoUpdate(net, opt, critic_opt, r, s, &rng);
  std::vector<torch::Tensor> out;
  for (const auto& p : net->parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST(PpoUpdateTest, SplittingTheMinibatchOverThreadsTakesTheSameStepsUpToRounding) {
  for (const bool critic_only : {false, true}) {
    const std::vector<torch::Tensor> whole = ParametersAfterUpdate(1, critic_only);
    const std::vector<torch::Tensor> split = ParametersAfterUpdate(3, critic_only);
    double moved = 0.0;
    torch::manual_seed(5);
    NetConfig c;
    c.hidden1 = c.hidden2 = 32;
    PolicyNet initial(c);  // the same draw as the nets above
    const std::vector<torch::Tensor> start = initial->parameters();
    for (std::size_t i = 0; i < whole.size(); ++i) {
      EXPECT_TRUE(torch::allclose(whole[i], split[i], /*rtol=*/1e-4, /*atol=*/1e-5)) << "parameter " << i;
      moved = std::max(moved, (whole[i] - start[i]).abs().max().item<double>());
    }
    EXPECT_GT(moved, 1e-3) << "the update must move the parameters for the comparison to mean anything";
  }
}

// 97 samples in minibatches of 32: the last has one row, so it runs on one shard of three, and
// the next epoch's minibatches on all three again (no shard's older gradients may count).
TEST(PpoUpdateTest, AMinibatchOfFewerRowsThanShardsStillTakesTheWholeMinibatchsStep) {
  const std::vector<torch::Tensor> whole = ParametersAfterUpdate(1, false, 97, 2);
  const std::vector<torch::Tensor> split = ParametersAfterUpdate(3, false, 97, 2);
  for (std::size_t i = 0; i < whole.size(); ++i) {
    EXPECT_TRUE(torch::allclose(whole[i], split[i], /*rtol=*/1e-4, /*atol=*/1e-5)) << "parameter " << i;
  }
}

// A non-finite return in the second shard of the second minibatch: that shard's loss gives no
// gradients, and the update must say it diverged (the shard's gradients of the first
// minibatch must not stand in for them).
TEST(PpoUpdateTest, ANonFiniteLossInOneShardOfALaterMinibatchIsDivergence) {
  torch::manual_seed(5);
  NetConfig c;
  c.hidden1 = c.hidden2 = 32;
  PolicyNet net(c);
  Rollout r = RandomRollout(net, 96, 11);
  std::vector<int> order(96);
  std::iota(order.begin(), order.end(), 0);
  core::Rng shuffle(6);  // PpoUpdate's first draw: the first epoch's order
  shuffle.Shuffle(order.begin(), order.end());
  r.returns[order[32 + 20]] = std::numeric_limits<float>::quiet_NaN();  // minibatch 2, row 20 of 32
  ShardedAdam opt(net->parameters(), torch::optim::AdamOptions(1e-2), 1);
  ShardedAdam critic_opt(net->critic_parameters(), torch::optim::AdamOptions(1e-2), 1);
  PpoSettings s;
  s.epochs = 1;
  s.minibatch = 32;
  s.shards = 2;
  core::Rng rng(6);
  const PpoStats stats = PpoUpdate(net, opt, critic_opt, r, s, &rng);
  EXPECT_TRUE(stats.diverged);
  EXPECT_EQ(stats.minibatches, 1);  // the first minibatch's step only
}

TEST(PpoUpdateTest, ASplitUpdateGivesTheSameBytesEveryRun) {
  const std::vector<torch::Tensor> a = ParametersAfterUpdate(2, false), b = ParametersAfterUpdate(2, false);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << "parameter " << i;
}

// The per-parameter steps split over threads against LibTorch's own clip_grad_norm_ and
// Adam::step, bit for bit, over several steps (the states are created on the first).
// The same bytes (torch::equal would take -0 for +0).
bool SameBytes(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.defined() != b.defined()) return false;
  if (!a.defined()) return true;
  const torch::Tensor x = a.contiguous(), y = b.contiguous();
  return x.sizes() == y.sizes() && x.scalar_type() == y.scalar_type() &&
         std::memcmp(x.data_ptr(), y.data_ptr(), x.nbytes()) == 0;
}

const torch::optim::AdamParamState* AdamState(torch::optim::Adam& opt, const torch::Tensor& p) {
  auto it = opt.state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
  return it == opt.state().end() ? nullptr : static_cast<const torch::optim::AdamParamState*>(it->second.get());
}

struct StepCase {
  int shards;
  int groups;                // ShardedAdam's optimisers, stepped side by side
  double weight_decay;
  bool strided_gradients;    // shard gradients as non-contiguous views
};

// Four steps of ShardedAdam against the library's way on twin networks: zero_grad, each
// parameter's shard gradients summed in order, clip_grad_norm_, Adam::step. The first step is
// large enough to be clipped; from step 2 on parameter 1 gets no gradient from any shard (an
// unused parameter), and parameter 2 never gets one (no Adam state).
void ExpectLibraryBits(const StepCase& t) {
  SCOPED_TRACE(testing::Message() << "shards " << t.shards << ", groups " << t.groups << ", weight decay "
                                  << t.weight_decay << ", strided " << t.strided_gradients);
  NetConfig c;
  c.hidden1 = 21;
  c.hidden2 = 40;
  torch::manual_seed(11);
  PolicyNet reference(c), split(c);
  const std::vector<torch::Tensor> pr = reference->parameters(), ps = split->parameters();
  {
    torch::NoGradGuard no_grad;
    for (std::size_t i = 0; i < pr.size(); ++i) ps[i].copy_(pr[i]);
  }
  const auto options = torch::optim::AdamOptions(3e-3).betas({0.8, 0.99}).weight_decay(t.weight_decay);
  torch::optim::Adam opt_r(pr, options);
  ShardedAdam opt_s(ps, options, t.groups);
  for (int step = 0; step < 4; ++step) {
    std::vector<std::vector<torch::Tensor>> grads(t.shards);
    for (auto& g : grads) {
      for (const auto& p : pr) {
        const double scale = step == 0 ? 5.0 : 0.01;
        if (t.strided_gradients && p.dim() == 2) {
          g.push_back((torch::randn({p.size(1), p.size(0)}) * scale).t());  // a transposed view
        } else {
          g.push_back(torch::randn_like(p) * scale);
        }
      }
      if (step >= 2) g[1] = torch::Tensor();
      g[2] = torch::Tensor();
    }
    opt_r.zero_grad();
    for (std::size_t i = 0; i < pr.size(); ++i) {
      if (!grads[0][i].defined()) continue;
      torch::Tensor sum = grads[0][i].clone();
      for (int k = 1; k < t.shards; ++k) sum.add_(grads[k][i]);
      torch::Tensor p = pr[i];
      p.mutable_grad() = sum;
    }
    const double norm_r = torch::nn::utils::clip_grad_norm_(pr, 0.5);
    opt_r.step();
    const double norm_s = opt_s.Step(grads, 0.5);
    EXPECT_EQ(norm_r, norm_s) << "step " << step;
    if (step == 0) {
      EXPECT_GT(norm_r, 0.5);  // clipped
    }
    if (step >= 2) {
      EXPECT_TRUE(ps[1].grad().defined());
      EXPECT_EQ(ps[1].grad().abs().sum().item<double>(), 0.0) << "an unused parameter's gradient is zeroed";
    }
    for (std::size_t i = 0; i < pr.size(); ++i) {
      EXPECT_TRUE(SameBytes(pr[i].grad(), ps[i].grad())) << "step " << step << " gradient " << i;
      EXPECT_TRUE(SameBytes(pr[i], ps[i])) << "step " << step << " parameter " << i;
      const torch::optim::AdamParamState* sr = AdamState(opt_r, pr[i]);
      const torch::optim::AdamParamState* ss = opt_s.StateOf(i);
      ASSERT_EQ(sr == nullptr, ss == nullptr) << "parameter " << i << ": Adam state in one only";
      EXPECT_EQ(sr == nullptr, i == 2) << "parameter " << i;
      if (!sr) continue;
      EXPECT_EQ(sr->step(), ss->step()) << "parameter " << i;
      EXPECT_TRUE(SameBytes(sr->exp_avg(), ss->exp_avg())) << "step " << step << " exp_avg " << i;
      EXPECT_TRUE(SameBytes(sr->exp_avg_sq(), ss->exp_avg_sq())) << "step " << step << " exp_avg_sq " << i;
    }
  }
}

TEST(ParameterStepsTest, ShardGradientsSummedInOrderThenTheLibrarysStep) {
  ExpectLibraryBits({/*shards=*/3, /*groups=*/2, /*weight_decay=*/0.0, /*strided_gradients=*/false});
  ExpectLibraryBits({1, 1, 0.0, false});
  ExpectLibraryBits({2, 2, 0.0, true});
  ExpectLibraryBits({2, 3, 0.01, false});
}

TEST(ParameterStepsTest, RefusesGradientsOfOtherParameters) {
  NetConfig c;
  PolicyNet net(c);
  const std::vector<torch::Tensor> all = net->parameters(), critic = net->critic_parameters();
  ShardedAdam critic_opt(critic, torch::optim::AdamOptions(1e-3), 2);
  std::vector<std::vector<torch::Tensor>> grads(1);
  for (const auto& p : all) grads[0].push_back(torch::zeros_like(p));
  EXPECT_THROW(critic_opt.Step(grads, 0.5), std::logic_error);
}

// However many groups are asked for, the optimiser keeps every parameter once, in order.
TEST(ParameterStepsTest, GroupsKeepEveryParameterInOrder) {
  NetConfig c;
  PolicyNet net(c);
  const std::vector<torch::Tensor> all = net->parameters();
  for (int groups : {1, 2, 3, 1000}) {
    ShardedAdam opt(all, torch::optim::AdamOptions(1e-3), groups);
    ASSERT_EQ(opt.params().size(), all.size());
    for (std::size_t i = 0; i < all.size(); ++i) EXPECT_TRUE(opt.params()[i].is_same(all[i]));
  }
}

}  // namespace
}  // namespace vp::learning
