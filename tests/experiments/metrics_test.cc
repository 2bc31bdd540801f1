#include "experiments/metrics.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace canopy::experiments {
namespace {

TEST(TimingStatsTest, MedianPercentileMax) {
  TimingStats s;
  EXPECT_FALSE(s.Median().has_value());
  for (double x : {5.0, 1.0, 3.0, 2.0, 4.0}) s.Add(x);
  EXPECT_DOUBLE_EQ(*s.Median(), 3.0);
  EXPECT_DOUBLE_EQ(*s.Max(), 5.0);
  EXPECT_DOUBLE_EQ(*s.Percentile(0.95), 5.0);
  EXPECT_DOUBLE_EQ(*s.Percentile(0.4), 2.0);
  s.Add(6.0);
  EXPECT_DOUBLE_EQ(*s.Median(), 3.5);
}

TEST(MetricsJsonTest, AbsentFiguresAreNull) {
  Metrics m;
  m.scenario = "x";
  m.path_length_m = 12.5;
  m.sim_time_s = 10.0;
  m.wall_time_s = 2.0;
  const auto j = nlohmann::json::parse(MetricsToJson(m));
  EXPECT_TRUE(j["e_dist_mean"].is_null());
  EXPECT_TRUE(j["bandwidth_kbps"]["map"].is_null());
  EXPECT_DOUBLE_EQ(j["path_length_m"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(j["real_time_factor"].get<double>(), 5.0);
  EXPECT_EQ(j["timing_ms"]["dpso"]["count"].get<int>(), 0);
  EXPECT_TRUE(j["timing_ms"]["dpso"]["median"].is_null());
  const auto k = nlohmann::json::parse(MetricsToJson(m, false));
  EXPECT_FALSE(k.contains("wall_time_s"));
  EXPECT_FALSE(k.contains("timing_ms"));
}

}  // namespace
}  // namespace canopy::experiments
