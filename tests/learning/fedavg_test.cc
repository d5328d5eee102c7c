// FedAvg's arithmetic by hand: the weighted mean of known parameter sets, identical models,
// the normaliser statistics merged as if one process had seen every client's data, and the
// update's wire format.

#include "learning/fedavg.h"

#include "base/config_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace vp::learning {
namespace {

using Moments = PolicyParameters::Moments;

// Population mean and variance of each column of `rows`.
Moments MomentsOf(const std::vector<std::vector<double>>& rows) {
  Moments m;
  const std::size_t d = rows.front().size();
  m.mean.assign(d, 0.0);
  m.var.assign(d, 0.0);
  for (const auto& r : rows) {
    for (std::size_t k = 0; k < d; ++k) m.mean[k] += r[k] / rows.size();
  }
  for (const auto& r : rows) {
    for (std::size_t k = 0; k < d; ++k) m.var[k] += (r[k] - m.mean[k]) * (r[k] - m.mean[k]) / rows.size();
  }
  m.count = static_cast<double>(rows.size());
  return m;
}

PolicyParameters Params(std::vector<float> weights, const Moments& m) {
  PolicyParameters p;
  p.weights = std::move(weights);
  p.ego = m;
  p.entities = m;
  return p;
}

TEST(FedAvgTest, AveragingIdenticalModelsChangesNothing) {
  const Moments m = MomentsOf({{1.0, 2.0}, {3.0, -1.0}});
  const PolicyParameters p = Params({0.1f, -2.5f, 3.0e-7f, 1234.5f}, m);
  for (Weighting w : {Weighting::kSamples, Weighting::kUniform}) {
    const PolicyParameters out = Average(p, {{p, 3.0}, {p, 7.0}, {p, 11.0}}, w);
    EXPECT_EQ(out.weights, p.weights);  // bit for bit
    EXPECT_EQ(out.ego.mean, m.mean);
    EXPECT_EQ(out.ego.var, m.var);
    EXPECT_EQ(out.ego.count, m.count);
  }
}

TEST(FedAvgTest, WeightedAverageOfTwoKnownSetsIsExact) {
  const Moments m = MomentsOf({{0.0}});
  const PolicyParameters global = Params({0.f, 0.f, 0.f}, m);
  const PolicyParameters a = Params({1.f, 2.f, 3.f}, m), b = Params({5.f, 6.f, 7.f}, m);
  // By samples 1 : 3, (1 * a + 3 * b) / 4 = {4, 5, 6}; uniform, (a + b) / 2 = {3, 4, 5}.
  EXPECT_EQ(Average(global, {{a, 1.0}, {b, 3.0}}, Weighting::kSamples).weights, (std::vector<float>{4.f, 5.f, 6.f}));
  EXPECT_EQ(Average(global, {{a, 1.0}, {b, 3.0}}, Weighting::kUniform).weights, (std::vector<float>{3.f, 4.f, 5.f}));
  // No update: the global model stays.
  EXPECT_EQ(Average(global, {}, Weighting::kSamples).weights, global.weights);
}

TEST(FedAvgTest, NormaliserStatisticsMergeAsOneDataset) {
  // The global statistics summarise G; client 1 added A to them, client 2 added B.
  const std::vector<std::vector<double>> g = {{1.0, 10.0}, {2.0, 12.0}, {4.0, 9.0}};
  const std::vector<std::vector<double>> a = {{7.0, -3.0}, {8.0, 0.5}};
  const std::vector<std::vector<double>> b = {{-1.0, 4.0}, {0.0, 4.0}, {2.5, 5.0}, {3.0, 6.0}};
  auto join = [](std::vector<std::vector<double>> x, const std::vector<std::vector<double>>& y) {
    x.insert(x.end(), y.begin(), y.end());
    return x;
  };
  const PolicyParameters global = Params({0.f}, MomentsOf(g));
  const PolicyParameters c1 = Params({0.f}, MomentsOf(join(g, a)));
  const PolicyParameters c2 = Params({0.f}, MomentsOf(join(g, b)));
  const Moments expected = MomentsOf(join(join(g, a), b));
  const Moments merged = Average(global, {{c1, 2.0}, {c2, 4.0}}, Weighting::kSamples).ego;
  EXPECT_EQ(merged.count, 9.0);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(merged.mean[k], expected.mean[k], 1e-12);
    EXPECT_NEAR(merged.var[k], expected.var[k], 1e-12);
  }
  // A client that added nothing (frozen normaliser) leaves the statistics as they were.
  const Moments same = Average(global, {{global, 5.0}}, Weighting::kSamples).ego;
  EXPECT_EQ(same.mean, global.ego.mean);
  EXPECT_EQ(same.var, global.ego.var);
  EXPECT_EQ(same.count, global.ego.count);
}

TEST(FedAvgTest, RemoveUndoesCombine) {
  const Moments p = MomentsOf({{1.0}, {5.0}}), q = MomentsOf({{2.0}, {2.0}, {9.0}});
  const Moments back = Remove(Combine(p, q), p);
  EXPECT_EQ(back.count, q.count);
  EXPECT_NEAR(back.mean[0], q.mean[0], 1e-12);
  EXPECT_NEAR(back.var[0], q.var[0], 1e-12);
}

TEST(FedAvgTest, UpdatesRoundTripAndCorruptionIsDetected) {
  ClientUpdate u{Params({1.5f, -2.f, 3.25f}, MomentsOf({{1.0, 2.0}, {2.0, 5.0}})), 640.0};
  const std::string bytes = Pack(u);
  const ClientUpdate back = Unpack(bytes);
  EXPECT_EQ(back.samples, 640.0);
  EXPECT_EQ(back.params.weights, u.params.weights);
  EXPECT_EQ(back.params.entities.var, u.params.entities.var);
  std::string flipped = bytes;
  flipped[20] ^= 0x01;
  EXPECT_THROW(Unpack(flipped), io::ConfigError);
  EXPECT_THROW(Unpack(bytes.substr(0, bytes.size() - 9)), io::ConfigError);
}

}  // namespace
}  // namespace vp::learning
