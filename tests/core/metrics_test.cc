#include "core/metrics.h"

#include "planners/reactive.h"
#include "test_world.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

TEST(MetricsTest, RatesAreFractionsOfMissionsAndSumToOne) {
  const Model model = testing::PaperModel();
  planners::StraightController straight;
  RunOptions o;
  o.episodes = 10;
  o.seed = 3;
  const RunResult run = RunEpisodes(model, &straight, o);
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
