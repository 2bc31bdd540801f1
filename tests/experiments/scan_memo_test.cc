#include "experiments/scan_memo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "planner/formation/formation.h"
#include "test_support/forest_frames.h"

namespace canopy::experiments {
namespace {

using planner::Autopilot;
using planner::mapping::MapBuilder;
using planner::mapping::MapBuilderParams;
using planner::mapping::OccupancyGrid;
using planner::mapping::ShareMode;

bool SameGrid(const OccupancyGrid& a, const OccupancyGrid& b) {
  return a.window_origin() == b.window_origin() &&
         std::equal(a.log_odds_storage().begin(), a.log_odds_storage().end(),
                    b.log_odds_storage().begin(), b.log_odds_storage().end()) &&
         std::equal(a.known_storage().begin(), a.known_storage().end(), b.known_storage().begin(),
                    b.known_storage().end());
}

// Receivers sharing a memo hold the grids of receivers that take every message themselves, bit
// for bit, for GMM and raw messages: two whose own cameras see other things (their maps differ,
// so the marks must not depend on what a map holds), and one whose window is elsewhere (it walks
// every message itself).
TEST(ScanMemoTest, ReceiversSharingAMemoHoldTheGridsOfReceiversThatDoNot) {
  const planner::mapping::testing::ForestFlight flight =
      planner::mapping::testing::MakeForestFlight(1, 26);
  const planner::formation::Formation f = planner::formation::FromPoints(
      "square", {{0, 0.6, 0}, {0, -0.6, 0}, {-1.2, 0.6, 0}, {-1.2, -0.6, 0}});
  const Eigen::Vector3d c = flight.center_W;
  const std::vector<Eigen::Vector3d> here = {
      c + Eigen::Vector3d(0, 0.6, 0), c + Eigen::Vector3d(0, -0.6, 0),
      c + Eigen::Vector3d(-1.2, 0.6, 0), c + Eigen::Vector3d(-1.2, -0.6, 0)};
  std::vector<Eigen::Vector3d> away = here;
  for (Eigen::Vector3d& p : away) p.x() += 0.55;
  for (const ShareMode mode : {ShareMode::kGmm, ShareMode::kRawCloud}) {
    planner::AutopilotParams params;
    params.map.share_mode = mode;
    params.map.grid.hit_thickness = 0.5;
    params.map.grid.miss_skip_distance = 0.2;
    params.map.share_min_new_fraction = 0.0;  // the sender shares every frame
    MapBuilderParams sender_params = params.map;
    MapBuilder sender(sender_params, c);
    ScanMemo memo(params.map.grid, 4);
    std::vector<std::unique_ptr<Autopilot>> shared, alone;
    for (int k = 0; k < 3; ++k) {
      const std::vector<Eigen::Vector3d>& starts = k == 2 ? away : here;
      shared.push_back(std::make_unique<Autopilot>(k + 1, f, c, starts, 0.0, params, 7));
      alone.push_back(std::make_unique<Autopilot>(k + 1, f, c, starts, 0.0, params, 7));
    }
    ASSERT_NE(shared[2]->map().grid().window_origin(), shared[0]->map().grid().window_origin());
    Rng rng(5);
    const std::size_t n = flight.frames.size();
    for (std::size_t i = 0; i < n; ++i) {
      const auto& frame = flight.frames[i];
      if (i % 3 == 0) {
        const auto& g = flight.frames[n - 1 - i];
        for (int k = 0; k < 2; ++k) {
          shared[k]->OnDepthFrame(0.1 * i, g.origin_W, g.points_W);
          alone[k]->OnDepthFrame(0.1 * i, g.origin_W, g.points_W);
        }
      }
      const std::vector<std::uint8_t> m =
          sender.OnOwnFrame(0.1 * i, frame.origin_W, frame.points_W, &rng);
      ASSERT_FALSE(m.empty());
      for (int k = 0; k < 3; ++k) {
        const planner::MapMessageResult r = memo.Insert(m, shared[k].get());
        EXPECT_TRUE(r.inserted);
        EXPECT_GE(r.map_ms, 0.0);
        ASSERT_TRUE(alone[k]->OnMapMessage(m).inserted);
      }
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(SameGrid(shared[k]->map().grid(), alone[k]->map().grid())) << k;
      EXPECT_EQ(shared[k]->map().stats().messages_inserted, static_cast<std::int64_t>(n));
    }
    EXPECT_FALSE(shared[0]->map().grid().OccupiedCells().empty());
    // Receiver 0 walks each message, receiver 1 reuses it, receiver 2 walks its own.
    EXPECT_EQ(memo.hits(), static_cast<std::int64_t>(n));
    EXPECT_EQ(memo.misses(), static_cast<std::int64_t>(2 * n));
  }
}

// A malformed message is counted as rejected by every receiver and never stored.
TEST(ScanMemoTest, AMalformedMessageIsRejectedByEachReceiverAndNotStored) {
  const planner::formation::Formation f =
      planner::formation::FromPoints("pair", {{0, 0.6, 0}, {0, -0.6, 0}});
  const planner::AutopilotParams params;
  Autopilot a(0, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 3);
  Autopilot b(1, f, {6, 0, 1}, {{0, 0.6, 1}, {0, -0.6, 1}}, 0.0, params, 3);
  ScanMemo memo(params.map.grid);
  const std::vector<std::uint8_t> junk = {1, 2, 3, 4, 5, 6, 7};
  EXPECT_FALSE(memo.Insert(junk, &a).inserted);
  EXPECT_FALSE(memo.Insert(junk, &b).inserted);
  EXPECT_EQ(a.map().stats().messages_rejected, 1);
  EXPECT_EQ(b.map().stats().messages_rejected, 1);
  EXPECT_EQ(memo.hits(), 0);
  EXPECT_EQ(memo.misses(), 2);
  EXPECT_THROW(ScanMemo(params.map.grid, 0), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::experiments
