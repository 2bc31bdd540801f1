#include "planner/mapping/map_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <iterator>
#include <set>
#include <tuple>

#include "planner/mapping/resample.h"
#include "planner/mapping/voxel_downsample.h"
#include "test_support/forest_frames.h"
#include "world_gen/world_description.h"

namespace canopy::planner::mapping {
namespace {

using Key = std::tuple<int, int, int>;

// Fraction of `from`'s cells that have a cell of `to` within `radius_cells` (centre distance).
double CoveredFraction(const std::vector<Eigen::Vector3i>& from,
                       const std::vector<Eigen::Vector3i>& to, int radius_cells) {
  std::set<Key> target;
  for (const auto& c : to) target.insert({c.x(), c.y(), c.z()});
  int covered = 0;
  for (const auto& c : from) {
    bool found = false;
    for (int dz = -radius_cells; dz <= radius_cells && !found; ++dz)
      for (int dy = -radius_cells; dy <= radius_cells && !found; ++dy)
        for (int dx = -radius_cells; dx <= radius_cells && !found; ++dx)
          if (dx * dx + dy * dy + dz * dz <= radius_cells * radius_cells)
            found = target.count({c.x() + dx, c.y() + dy, c.z() + dz}) > 0;
    covered += found ? 1 : 0;
  }
  return from.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(from.size());
}

class ForestFlightTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { flight_ = new testing::ForestFlight(testing::MakeForestFlight(1, 26)); }
  static void TearDownTestSuite() {
    delete flight_;
    flight_ = nullptr;
  }
  static testing::ForestFlight* flight_;
};
testing::ForestFlight* ForestFlightTest::flight_ = nullptr;

// The map one UAV rebuilds from its GMM messages alone (its own frames through its own
// message, as a receiver rebuilds them) against the map of the raw clouds, and the bytes each
// kind of message takes, at a downsampling voxel edge. Without the trunk fill: this compares
// what the messages carry, and the fill (which finds a trunk in one map and not in the other
// where an arc is near its limits) is measured against the world itself below.
struct RebuiltMap {
  double recall = 0.0;     // raw map's cells with a GMM map cell within 0.2 m
  double precision = 0.0;  // and the converse
  double raw_to_gmm_bytes = 0.0;
  double points_per_frame = 0.0;
};

RebuiltMap RebuildFromGmms(const testing::ForestFlight& flight, double voxel_size) {
  MapBuilderParams gmm_params;
  gmm_params.voxel_size = voxel_size;
  gmm_params.own_frames_raw = false;
  gmm_params.grid.trunk_fill_max_radius = 0.0;
  MapBuilderParams raw_params = gmm_params;
  raw_params.share_mode = ShareMode::kRawCloud;
  MapBuilder gmm_map(gmm_params, flight.center_W);
  MapBuilder raw_map(raw_params, flight.center_W);
  Rng rng(2024);
  std::size_t gmm_bytes = 0;
  std::size_t raw_bytes = 0;
  std::int64_t points = 0;
  for (const testing::CameraFrame& frame : flight.frames) {
    EXPECT_GT(frame.points_W.size(), 100u);
    gmm_bytes += gmm_map.OnOwnFrame(0.0, frame.origin_W, frame.points_W, &rng).size();
    raw_bytes += raw_map.OnOwnFrame(0.0, frame.origin_W, frame.points_W, nullptr).size();
    points += gmm_map.stats().last_num_points;
  }
  const std::vector<Eigen::Vector3i> raw_cells = raw_map.grid().OccupiedCells();
  const std::vector<Eigen::Vector3i> gmm_cells = gmm_map.grid().OccupiedCells();
  EXPECT_GT(raw_cells.size(), 500u);
  RebuiltMap r;
  r.recall = CoveredFraction(raw_cells, gmm_cells, 2);
  r.precision = CoveredFraction(gmm_cells, raw_cells, 2);
  r.raw_to_gmm_bytes = static_cast<double>(raw_bytes) / static_cast<double>(gmm_bytes);
  r.points_per_frame = static_cast<double>(points) / static_cast<double>(flight.frames.size());
  std::cout << "voxel " << voxel_size << ": raw cells " << raw_cells.size() << " gmm cells "
            << gmm_cells.size() << " recall " << r.recall << " precision " << r.precision
            << " points/frame " << r.points_per_frame << " raw/gmm bytes " << r.raw_to_gmm_bytes
            << "\n";
  return r;
}

// A frame is shared when enough of it is new to the own map (its cells not yet occupied there:
// a cell takes a few hits), or when a keyframe interval has passed; a frame the map already
// explains goes into the own map only.
TEST_F(ForestFlightTest, OnlyFramesWithSomethingNewAreShared) {
  MapBuilderParams p;  // share_min_new_fraction 0.1, share_keyframe_interval_s 1.0
  MapBuilder map(p, flight_->center_W);
  Rng rng(3);
  const auto& a = flight_->frames[10];
  const auto& b = flight_->frames[20];  // 1 m further on: trunks not seen from a
  double t = 0.0;
  // The same view again and again: shared until the map holds it (a few hits), then not.
  int shared_a = 0;
  while (shared_a < 8 && !map.OnOwnFrame(t, a.origin_W, a.points_W, &rng).empty()) {
    ++shared_a;
    t += 0.1;
  }
  EXPECT_GE(shared_a, 1);
  ASSERT_LT(shared_a, 8) << "a repeated view kept being shared";
  EXPECT_LT(map.stats().last_new_fraction, 0.1);
  t += 0.1;
  double last_shared = t;
  ASSERT_FALSE(map.OnOwnFrame(t, b.origin_W, b.points_W, &rng).empty());  // new trunks
  EXPECT_GT(map.stats().last_new_fraction, 0.1);
  int shared_b = 1;
  for (t += 0.1; !map.OnOwnFrame(t, b.origin_W, b.points_W, &rng).empty(); t += 0.1) {
    last_shared = t;
    ASSERT_LT(++shared_b, 8) << "a repeated view kept being shared";
  }
  EXPECT_TRUE(map.OnOwnFrame(last_shared + 0.95, b.origin_W, b.points_W, &rng).empty());
  const std::int64_t before_keyframe = map.stats().frames_shared;
  EXPECT_FALSE(map.OnOwnFrame(last_shared + 1.0, b.origin_W, b.points_W, &rng).empty());
  EXPECT_EQ(map.stats().frames_shared, before_keyframe + 1);  // the keyframe
  EXPECT_EQ(map.next_sequence(), static_cast<std::uint32_t>(map.stats().frames_shared));
  // The frames not shared still went into the own map: it holds what a map of b alone holds
  // (three hits make a cell occupied).
  MapBuilder only_b(p, flight_->center_W);
  Rng rng2(3);
  for (int k = 0; k < 3; ++k) only_b.OnOwnFrame(0.1 * k, b.origin_W, b.points_W, &rng2);
  ASSERT_FALSE(only_b.grid().OccupiedCells().empty());
  for (const Eigen::Vector3i& c : only_b.grid().OccupiedCells()) {
    EXPECT_TRUE(map.grid().CellOccupied(c));
  }
  p.share_min_new_fraction = 1.5;
  EXPECT_THROW(MapBuilder(p, flight_->center_W), std::invalid_argument);
  p.share_min_new_fraction = 0.1;
  p.share_keyframe_interval_s = 0.0;
  EXPECT_THROW(MapBuilder(p, flight_->center_W), std::invalid_argument);
}

TEST_F(ForestFlightTest, MapRebuiltFromGmmsMatchesTheRawCloudMap) {
  // The default voxel, the grid's cell: about 600 points per frame.
  const RebuiltMap r = RebuildFromGmms(*flight_, MapBuilderParams{}.voxel_size);
  EXPECT_GE(r.recall, 0.95);
  EXPECT_GE(r.precision, 0.90);
  EXPECT_GE(r.raw_to_gmm_bytes, 12.0);
}

TEST_F(ForestFlightTest, AtHalfACellVoxelTheRawCloudIsFortyTimesTheGmm) {
  // 0.05 m voxels: three to four times the points, the same GMM size: the paper's ratio.
  const RebuiltMap r = RebuildFromGmms(*flight_, 0.05);
  EXPECT_GE(r.recall, 0.95);
  EXPECT_GE(r.precision, 0.90);
  EXPECT_GE(r.raw_to_gmm_bytes, 40.0);
}

// Occupied cells of a map by their centre's horizontal distance to the nearest trunk.
struct CellsAgainstTruth {
  int inside = 0;  // in a trunk
  int near = 0;    // within 0.1 m of its surface (the surface's own cells)
  int beyond = 0;
};

CellsAgainstTruth ClassifyOccupied(const OccupancyGrid& grid,
                                   const world_gen::WorldDescription& world) {
  CellsAgainstTruth out;
  for (const Eigen::Vector3i& c : grid.OccupiedCells()) {
    const Eigen::Vector2d x = grid.CellCenter(c).head<2>();
    double nearest = 1e9;
    for (const world_gen::Cylinder& trunk : world.cylinders) {
      nearest = std::min(nearest, (x - trunk.center_W).norm() - trunk.radius);
    }
    ++(nearest <= 0.0 ? out.inside : nearest <= 0.1 ? out.near : out.beyond);
  }
  return out;
}

// The trunk fill against the world: along the flight it adds a third again as many occupied
// cells inside trunks (their insides, which no frame sees) and none elsewhere. A map of
// resampled GMM messages is not filled (ScanPoints::kResampled): it stays as it was.
TEST_F(ForestFlightTest, TrunkFillAddsCellsInsideTrunksOnly) {
  for (const bool gmm : {false, true}) {
    CellsAgainstTruth by_fill[2];
    for (const bool fill : {false, true}) {
      MapBuilderParams p;
      p.grid.trunk_fill_max_radius = fill ? 1.0 : 0.0;
      if (gmm) {
        p.own_frames_raw = false;
      } else {
        p.share_mode = ShareMode::kRawCloud;
      }
      MapBuilder map(p, flight_->center_W);
      Rng rng(2024);
      for (const testing::CameraFrame& frame : flight_->frames) {
        map.OnOwnFrame(0.0, frame.origin_W, frame.points_W, &rng);
      }
      by_fill[fill ? 1 : 0] = ClassifyOccupied(map.grid(), flight_->world.world);
    }
    const CellsAgainstTruth& off = by_fill[0];
    const CellsAgainstTruth& on = by_fill[1];
    std::cout << (gmm ? "gmm" : "raw") << " inside / near / beyond, fill off " << off.inside
              << " / " << off.near << " / " << off.beyond << ", on " << on.inside << " / "
              << on.near << " / " << on.beyond << "\n";
    if (gmm) {
      EXPECT_EQ(on.inside, off.inside);
      EXPECT_EQ(on.near, off.near);
      EXPECT_EQ(on.beyond, off.beyond);
      continue;
    }
    EXPECT_GT(on.inside, off.inside * 1.25);
    const int added = (on.inside + on.near + on.beyond) - (off.inside + off.near + off.beyond);
    EXPECT_GT(added, 0);
    EXPECT_LE(on.beyond - off.beyond, 0.01 * added);
    EXPECT_GE(on.beyond, off.beyond);  // the fill only adds
  }
}

// At the grid's cell the voxel filter keeps one point per cell a frame hits (its voxels are the
// cells), so a scan's hit cells are those of the twice finer cloud, from far fewer rays.
TEST_F(ForestFlightTest, VoxelsOfTheGridCellKeepTheHitsOfTheFinerCloud) {
  const OccupancyGridParams params = MapBuilderParams{}.grid;
  ASSERT_EQ(MapBuilderParams{}.voxel_size, params.resolution);
  std::size_t fine_rays = 0;
  std::size_t cell_rays = 0;
  std::size_t hits = 0;
  std::size_t coarse_hits = 0;
  std::size_t differing = 0;
  for (const testing::CameraFrame& frame : flight_->frames) {
    auto hit_cells = [&](double voxel, std::size_t* rays) {
      const std::vector<Eigen::Vector3d> points = VoxelDownsample(frame.points_W, voxel);
      *rays += points.size();
      OccupancyGrid grid(params, flight_->center_W);
      const ScanMarks marks = grid.MarkRays(frame.origin_W, points);
      std::set<int> cells;
      for (std::size_t i = 0; i < marks.cells.size(); ++i) {
        if (marks.flags[i] == 2) cells.insert(marks.cells[i]);
      }
      return cells;
    };
    const std::set<int> fine = hit_cells(0.5 * params.resolution, &fine_rays);
    const std::set<int> coarse = hit_cells(params.resolution, &cell_rays);
    std::vector<int> only_one;
    std::set_symmetric_difference(fine.begin(), fine.end(), coarse.begin(), coarse.end(),
                                  std::back_inserter(only_one));
    hits += fine.size();
    coarse_hits += coarse.size();
    differing += only_one.size();
  }
  std::cout << "hit cells " << hits << ", in one cloud's scans only " << differing << ", rays "
            << fine_rays << " -> " << cell_rays << "\n";
  ASSERT_GT(hits, 10000u);
  EXPECT_LE(static_cast<double>(differing), 1e-3 * static_cast<double>(hits));
  EXPECT_LT(static_cast<double>(cell_rays), 0.4 * static_cast<double>(fine_rays));
  // And one ray per hit cell: no two points of the coarse cloud end in the same cell.
  EXPECT_EQ(cell_rays, coarse_hits);
}

TEST_F(ForestFlightTest, BuildersThatReceivedTheSameMessagesHoldIdenticalGrids) {
  // Two senders fly the same path, offset in time; a third UAV only listens. Own frames go in
  // through the own message (own_frames_raw = false), as every receiver rebuilds them.
  MapBuilderParams p0;
  p0.sender_id = 0;
  p0.own_frames_raw = false;
  p0.share_min_new_fraction = 0.0;  // every frame makes a message
  MapBuilderParams p1 = p0;
  p1.sender_id = 1;
  MapBuilder uav0(p0, flight_->center_W);
  MapBuilder uav1(p1, flight_->center_W);
  MapBuilderParams p2;
  p2.sender_id = 2;
  MapBuilder uav2(p2, flight_->center_W);
  Rng rng0(10);
  Rng rng1(11);
  const std::size_t n = flight_->frames.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& f0 = flight_->frames[i];
    const auto& f1 = flight_->frames[n - 1 - i];
    const std::vector<std::uint8_t> m0 = uav0.OnOwnFrame(0.1 * i, f0.origin_W, f0.points_W, &rng0);
    const std::vector<std::uint8_t> m1 = uav1.OnOwnFrame(0.1 * i, f1.origin_W, f1.points_W, &rng1);
    ASSERT_FALSE(m0.empty());
    // Every UAV gets both messages in the same order (own one first for uav0).
    EXPECT_TRUE(uav0.OnMessage(m1));
    EXPECT_TRUE(uav1.OnMessage(m0));
    EXPECT_TRUE(uav2.OnMessage(m0));
    EXPECT_TRUE(uav2.OnMessage(m1));
  }
  EXPECT_EQ(uav2.stats().messages_inserted, static_cast<std::int64_t>(2 * n));
  // uav0 and uav2 applied (m0, m1) in the same order every frame: bit-identical.
  ASSERT_EQ(uav0.grid().log_odds_storage().size(), uav2.grid().log_odds_storage().size());
  EXPECT_TRUE(std::equal(uav0.grid().log_odds_storage().begin(),
                         uav0.grid().log_odds_storage().end(),
                         uav2.grid().log_odds_storage().begin()));
  EXPECT_TRUE(std::equal(uav0.grid().known_storage().begin(), uav0.grid().known_storage().end(),
                         uav2.grid().known_storage().begin()));
  EXPECT_FALSE(uav0.grid().OccupiedCells().empty());
  uav0.UpdateEsdf();
  uav2.UpdateEsdf();
  const Eigen::Vector3d probe = flight_->frames[5].origin_W + Eigen::Vector3d(1.3, 0.2, 0.1);
  EXPECT_EQ(uav0.esdf().Distance(probe), uav2.esdf().Distance(probe));
}

// The two steps of OnMessage apart give OnMessage's grid, bit for bit, own frames in between
// included; ScanMessage changes no cell, and marks made for another window are refused and
// change nothing.
TEST_F(ForestFlightTest, ScanMessageThenInsertScanIsOnMessage) {
  for (const ShareMode mode : {ShareMode::kGmm, ShareMode::kRawCloud}) {
    MapBuilderParams params;
    params.share_mode = mode;
    params.share_min_new_fraction = 0.0;  // every frame makes a message
    params.grid.hit_thickness = 0.5;
    params.grid.miss_skip_distance = 0.2;
    MapBuilder sender(params, flight_->center_W);
    params.sender_id = 1;
    MapBuilder whole(params, flight_->center_W), split(params, flight_->center_W);
    MapBuilder elsewhere(params, flight_->center_W + Eigen::Vector3d(0.55, 0.0, 0.0));
    Rng rng(5), whole_rng(6), split_rng(6);
    const std::size_t n = flight_->frames.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 3 == 0) {
        const auto& g = flight_->frames[n - 1 - i];
        whole.OnOwnFrame(0.1 * i, g.origin_W, g.points_W, &whole_rng);
        split.OnOwnFrame(0.1 * i, g.origin_W, g.points_W, &split_rng);
      }
      const auto& f = flight_->frames[i];
      const std::vector<std::uint8_t> m = sender.OnOwnFrame(0.1 * i, f.origin_W, f.points_W, &rng);
      ASSERT_FALSE(m.empty());
      ASSERT_TRUE(whole.OnMessage(m));
      const std::vector<float> before(split.grid().log_odds_storage().begin(),
                                      split.grid().log_odds_storage().end());
      const wire::Parsed<ScanMarks> marks = split.ScanMessage(m);
      ASSERT_TRUE(marks.ok());
      ASSERT_TRUE(std::equal(before.begin(), before.end(), split.grid().log_odds_storage().begin(),
                             split.grid().log_odds_storage().end()));
      ASSERT_TRUE(split.InsertScan(*marks));
      EXPECT_FALSE(elsewhere.InsertScan(*marks));
    }
    EXPECT_TRUE(
        std::equal(whole.grid().log_odds_storage().begin(), whole.grid().log_odds_storage().end(),
                   split.grid().log_odds_storage().begin(), split.grid().log_odds_storage().end()));
    EXPECT_TRUE(std::equal(whole.grid().known_storage().begin(), whole.grid().known_storage().end(),
                           split.grid().known_storage().begin(),
                           split.grid().known_storage().end()));
    EXPECT_FALSE(split.grid().OccupiedCells().empty());
    EXPECT_EQ(split.stats().messages_inserted, static_cast<std::int64_t>(n));
    EXPECT_EQ(elsewhere.stats().messages_inserted, 0);
    EXPECT_TRUE(elsewhere.grid().OccupiedCells().empty());
  }
}

TEST_F(ForestFlightTest, EsdfFollowsTheMapIncrementally) {
  MapBuilder builder(MapBuilderParams{}, flight_->center_W);
  Rng rng(1);
  for (std::size_t i = 0; i < 8; ++i) {
    const auto& f = flight_->frames[i];
    builder.OnOwnFrame(0.0, f.origin_W, f.points_W, &rng);
    builder.UpdateEsdf();
  }
  const Esdf full(builder.params().esdf, builder.grid());
  const Eigen::Vector3i n = builder.grid().size_cells();
  for (int z = 0; z < n.z(); z += 3)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i c = builder.grid().window_origin() + Eigen::Vector3i(x, y, z);
        ASSERT_EQ(builder.esdf().CellDistance(c), full.CellDistance(c));
      }
  // Near a trunk the field is small and its gradient points away from it.
  const auto cells = builder.grid().OccupiedCells();
  ASSERT_FALSE(cells.empty());
  EXPECT_LT(builder.esdf().Distance(builder.grid().CellCenter(cells[cells.size() / 2])), 0.0);
}

TEST(MapBuilderTest, ModesReturnTheirMessages) {
  const auto flight = testing::MakeForestFlight(3, 1);
  const auto& f = flight.frames[0];
  Rng rng(1);
  MapBuilderParams p;
  p.share_mode = ShareMode::kRawCloud;
  MapBuilder raw(p, flight.center_W);
  const std::vector<std::uint8_t> raw_bytes = raw.OnOwnFrame(0.0, f.origin_W, f.points_W, &rng);
  EXPECT_EQ(raw_bytes.size(), kMessageHeaderBytes + 12u * raw.stats().last_num_points);
  p.share_mode = ShareMode::kNone;
  MapBuilder none(p, flight.center_W);
  EXPECT_TRUE(none.OnOwnFrame(0.0, f.origin_W, f.points_W, &rng).empty());
  // kNone and kRawCloud insert the same downsampled cloud.
  EXPECT_TRUE(std::equal(none.grid().log_odds_storage().begin(), none.grid().log_odds_storage().end(),
                         raw.grid().log_odds_storage().begin()));
  p.share_mode = ShareMode::kGmm;
  MapBuilder gmm(p, flight.center_W);
  const std::vector<std::uint8_t> gmm_bytes = gmm.OnOwnFrame(0.0, f.origin_W, f.points_W, &rng);
  EXPECT_EQ(gmm_bytes.size(), kMessageHeaderBytes + 14u * gmm.stats().last_num_components);
  EXPECT_EQ(gmm.next_sequence(), 1u);
  // A receiver of the raw message holds the sender's grid.
  MapBuilder receiver(p, flight.center_W);
  EXPECT_TRUE(receiver.OnMessage(raw_bytes));
  EXPECT_TRUE(std::equal(receiver.grid().log_odds_storage().begin(),
                         receiver.grid().log_odds_storage().end(),
                         raw.grid().log_odds_storage().begin()));
  // Empty frames send nothing.
  EXPECT_TRUE(gmm.OnOwnFrame(0.0, f.origin_W, std::vector<Eigen::Vector3d>{}, &rng).empty());
  EXPECT_THROW(gmm.OnOwnFrame(0.0, f.origin_W, f.points_W, nullptr), std::invalid_argument);
}

// A frame's free rays clear the own grid (downsampled, with own_frames_raw) and change nothing
// of what is shared: the message is that of the frame without them.
TEST(MapBuilderTest, FreeRaysClearTheOwnGridOnlyAndAreNotShared) {
  const Eigen::Vector3d origin(0.05, 0.05, 1.05);
  std::vector<Eigen::Vector3d> points;  // a patch of wall at x = 2.05, away from y = 0.75
  for (int j = -3; j <= 2; ++j) {
    for (int k = -2; k <= 2; ++k) points.emplace_back(2.05, 0.05 + 0.1 * j, 1.05 + 0.1 * k);
  }
  // Two free rays along y = 1, one a hair from the other (one voxel after downsampling).
  const std::vector<Eigen::Vector3d> free_ends{Eigen::Vector3d(3.05, 1.05, 1.05),
                                               Eigen::Vector3d(3.06, 1.05, 1.05)};
  MapBuilderParams p;
  Rng rng_a(3), rng_b(3);
  MapBuilder with(p, origin), without(p, origin);
  const std::vector<std::uint8_t> a = with.OnOwnFrame(0.0, origin, points, &rng_a, free_ends);
  const std::vector<std::uint8_t> b = without.OnOwnFrame(0.0, origin, points, &rng_b);
  EXPECT_EQ(a, b);
  const Eigen::Vector3d on_free_ray(2.05, 0.75, 1.05);  // (0.05 + 3 * 2/3, 0.05 + 1 * 2/3)
  EXPECT_TRUE(with.grid().IsKnown(on_free_ray));
  EXPECT_LT(with.grid().LogOdds(on_free_ray), 0.0);
  EXPECT_FALSE(without.grid().IsKnown(on_free_ray));
  EXPECT_TRUE(with.grid().IsOccupied(points[0]) == without.grid().IsOccupied(points[0]));
  // A frame with free rays only sends nothing and still clears.
  MapBuilder open(p, origin);
  EXPECT_TRUE(open.OnOwnFrame(0.0, origin, {}, &rng_a, free_ends).empty());
  EXPECT_TRUE(open.grid().IsKnown(on_free_ray));
  // Not through the own message: free rays are the camera's, the message's receivers never get
  // them, and a grid built from the own message stays that of every receiver.
  p.own_frames_raw = false;
  MapBuilder through_message(p, origin);
  through_message.OnOwnFrame(0.0, origin, points, &rng_b, free_ends);
  EXPECT_FALSE(through_message.grid().IsKnown(on_free_ray));
}

TEST(MapBuilderTest, MalformedMessagesAreCountedAndIgnored) {
  MapBuilder builder(MapBuilderParams{});
  const OccupancyGrid before = builder.grid();
  Gmm gmm;
  Gaussian3 c;
  c.weight = 1.0;
  c.mean = Eigen::Vector3d(1, 1, 1);
  c.covariance = 0.01 * Eigen::Matrix3d::Identity();
  gmm.components = {c};
  std::vector<std::uint8_t> bytes =
      SerializeMapMessage(FromGmm(gmm, 0, 0, 0.0, Eigen::Vector3d::Zero(), 100));
  Rng rng(8);
  int rejected = 0;
  for (int i = 0; i < 200; ++i) {
    std::vector<std::uint8_t> bad = bytes;
    bad[rng.UniformIndex(bad.size())] ^= 0x5A;
    rejected += builder.OnMessage(bad) ? 0 : 1;
    builder.OnMessage(std::span(bytes.data(), rng.UniformIndex(bytes.size())));
  }
  EXPECT_EQ(rejected, 200);
  EXPECT_EQ(builder.stats().messages_rejected, 400);
  EXPECT_EQ(builder.stats().messages_inserted, 0);
  EXPECT_TRUE(std::equal(before.log_odds_storage().begin(), before.log_odds_storage().end(),
                         builder.grid().log_odds_storage().begin()));
  EXPECT_TRUE(builder.OnMessage(bytes));
  EXPECT_EQ(builder.stats().messages_inserted, 1);
}

TEST(MapBuilderTest, RejectsBadParams) {
  MapBuilderParams p;
  p.voxel_size = 0.0;
  EXPECT_THROW(MapBuilder{p}, std::invalid_argument);
  p = MapBuilderParams{};
  p.em.points_per_component = 0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::mapping
