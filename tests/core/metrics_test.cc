#include "core/metrics.h"

#include "planners/reactive.h"
#include "test_world.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace vp::core {
namespace {

TEST(MetricsTest, WilsonIntervalKnownValues) {
  // Reference values from the closed form (Wilson 1927), z = 1.96.
  const Interval a = WilsonInterval(8, 10);
  EXPECT_NEAR(a.lo, 0.4902, 1e-4);
  EXPECT_NEAR(a.hi, 0.9433, 1e-4);
  const Interval b = WilsonInterval(0, 600);
  EXPECT_NEAR(b.lo, 0.0, 1e-15);
  EXPECT_NEAR(b.hi, 0.00636, 1e-5);
  const Interval c = WilsonInterval(549, 600);  // the paper's 91.5 %
  EXPECT_NEAR(c.lo, 0.8899, 1e-3);
  EXPECT_NEAR(c.hi, 0.9349, 1e-3);
}

TEST(MetricsTest, DescribeQuantiles) {
  const DistributionStats d = Describe({5, 1, 4, 2, 3});
  EXPECT_DOUBLE_EQ(d.mean, 3.0);
  EXPECT_DOUBLE_EQ(d.median, 3.0);
  EXPECT_NEAR(d.std, std::sqrt(2.5), 1e-12);
  EXPECT_DOUBLE_EQ(d.p5, 1.2);
  EXPECT_DOUBLE_EQ(d.p95, 4.8);
}

TEST(MetricsTest, DescribeFromValueCountsEqualsDescribeOfTheListBitForBit) {
  // Values with many repeats, as arrival times (multiples of dt) and episode rewards are.
  std::vector<double> values;
  std::map<double, std::int64_t> counts;
  for (int i = 0; i < 1000; ++i) {
    const double x = 0.1 * ((i * 7919) % 37) - 1.3;
    values.push_back(x);
    ++counts[x];
  }
  // The reference: the sorted-list formulas written out.
  std::vector<double> v = values;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  const double mean = sum / v.size();
  auto quantile = [&](double q) {
    const double pos = q * (v.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
  };
  const DistributionStats d = Describe(counts);
  EXPECT_EQ(d.count, 1000);
  EXPECT_EQ(d.mean, mean);  // exact: same additions in the same order
  EXPECT_EQ(d.median, quantile(0.5));
  EXPECT_EQ(d.p5, quantile(0.05));
  EXPECT_EQ(d.p95, quantile(0.95));
  EXPECT_EQ(d.min, v.front());
  EXPECT_EQ(d.max, v.back());
  const DistributionStats e = Describe(values);
  EXPECT_EQ(e.mean, d.mean);
  EXPECT_EQ(e.std, d.std);
  EXPECT_EQ(Describe(std::map<double, std::int64_t>{}).count, 0);
}

// `episodes` episodes of the straight-line controller from `seed`, every record kept.
RunResult StraightEpisodes(const Model& model, int episodes, std::uint64_t seed) {
  planners::StraightController straight;
  RunOptions o;
  o.episodes = episodes;
  o.seed = seed;
  return RunEpisodes(model, &straight, o);
}

TEST(MetricsTest, StreamedSummaryEqualsTheSummaryOfTheKeptRecords) {
  const Model model = testing::PaperModel();
  planners::StraightController straight;
  RunOptions kept;
  kept.episodes = 8;
  kept.seed = 5;
  const RunResult run = RunEpisodes(model, &straight, kept);
  RunOptions streamed = kept;
  streamed.keep_missions = false;
  SummaryAccumulator acc;
  std::vector<MissionRecord> seen;
  streamed.on_episode = [&](const std::vector<MissionRecord>& missions, double reward) {
    for (const MissionRecord& m : missions) {
      acc.AddMission(m);
      seen.push_back(m);
    }
    acc.AddEpisodeReward(reward);
  };
  const RunResult light = RunEpisodes(model, &straight, streamed);
  EXPECT_TRUE(light.missions.empty());
  EXPECT_TRUE(light.episode_rewards.empty());
  ASSERT_EQ(seen.size(), run.missions.size());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].episode, run.missions[i].episode);
    EXPECT_EQ(seen[i].uav, run.missions[i].uav);
    EXPECT_EQ(seen[i].reward, run.missions[i].reward);
  }
  nlohmann::json a, b, ca, cb;
  WriteSummaryJson(Summarise(run), run, &a);
  WriteSummaryJson(acc.Summary(), run, &b);  // timing keys from the same run
  EXPECT_EQ(a.dump(), b.dump());
  WriteStructureBreakdown(model, run, &ca);
  WriteStructureBreakdown(model, acc, &cb);
  EXPECT_EQ(ca.dump(), cb.dump());
  EXPECT_GT(acc.Summary().uav_structure, 0);  // the breakdown compared is not empty
  nlohmann::json pa, pb;
  WritePadBreakdown(model, run, &pa);
  WritePadBreakdown(model, acc, &pb);
  EXPECT_EQ(pa.dump(), pb.dump());
}

// Every mission is counted once, under its type and pad, and the cells add up to the totals.
TEST(MetricsTest, PadBreakdownCountsEveryMissionUnderItsTypeAndPad) {
  const Model model = testing::PaperModel();
  const RunResult run = StraightEpisodes(model, 20, 4);
  nlohmann::json j;
  WritePadBreakdown(model, run, &j);
  std::int64_t success = 0, collision = 0, timeout = 0;
  for (const auto& [key, cell] : j.items()) {
    EXPECT_TRUE(key.rfind("landing:pad_", 0) == 0 || key.rfind("takeoff:pad_", 0) == 0) << key;
    success += cell["success"].get<std::int64_t>();
    collision += cell["collision"].get<std::int64_t>();
    timeout += cell["timeout"].get<std::int64_t>();
  }
  const RunSummary s = Summarise(run);
  EXPECT_EQ(success, s.successes);
  EXPECT_EQ(collision, s.collisions);
  EXPECT_EQ(timeout, s.timeouts);
  EXPECT_EQ(success + collision + timeout, static_cast<std::int64_t>(run.missions.size()));
  // One mission checked by hand: its cell is named after its own type and pad.
  const MissionRecord& m = run.missions.front();
  const auto& pad = model.structure().components()[model.structure().pads()[m.pad].component].name;
  EXPECT_TRUE(j.contains(std::string(ToString(m.type)) + ":" + pad));
}

TEST(MetricsTest, RatesAreFractionsOfMissionsAndSumToOne) {
  const Model model = testing::PaperModel();
  const RunResult run = StraightEpisodes(model, 10, 3);
  ASSERT_EQ(run.missions.size(), 60u);
  const RunSummary s = Summarise(run);
  nlohmann::json j;
  WriteSummaryJson(s, run, &j);
  const double total = j["success_rate"].get<double>() + j["collision_rate"].get<double>() +
                       j["timeout_rate"].get<double>();
  EXPECT_NEAR(total, 1.0, 1e-12);
  const auto& b = j["collision_breakdown"];
  EXPECT_NEAR(b["uav_uav"].get<double>() + b["uav_structure"].get<double>() +
                  b["uav_nce"].get<double>(),
              j["collision_rate"].get<double>(), 1e-12);
  // Flying straight through the upper layer hits the structure.
  EXPECT_GT(s.uav_structure, 0);
  EXPECT_GT(j["env_steps_per_s"].get<double>(), 0.0);
  for (const MissionRecord& m : run.missions) {
    if (m.outcome == UavStatus::kSuccess) {
      EXPECT_GT(m.arrival_time_s, 0.0);
    } else {
      EXPECT_LT(m.arrival_time_s, 0.0);
    }
  }
}

}  // namespace
}  // namespace vp::core
