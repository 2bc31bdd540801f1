#include "planner/mapping/occupancy_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

#include "common/random.h"
#include "planner/mapping/raycast.h"
#include "planner/mapping/voxel_downsample.h"
#include "test_support/forest_frames.h"

namespace canopy::planner::mapping {
namespace {

double Logit(double p) { return std::log(p / (1.0 - p)); }

// A small window with the plain inverse sensor model: no inferred thickness behind a hit and
// no miss skipped before it (the tests of those two set them).
OccupancyGridParams SmallGrid() {
  OccupancyGridParams p;
  p.size_cells = Eigen::Vector3i(40, 30, 20);
  p.hit_thickness = 0.0;
  p.miss_skip_distance = 0.0;
  return p;
}

// Centre of global cell (x, y, z) at 0.1 m resolution.
Eigen::Vector3d C(int x, int y, int z) { return (Eigen::Vector3d(x, y, z).array() + 0.5) * 0.1; }

TEST(OccupancyGridTest, DefaultsArePaperValues) {
  const OccupancyGridParams p;
  EXPECT_EQ(p.resolution, 0.1);
  EXPECT_EQ(p.p_hit, 0.65);
  EXPECT_EQ(p.p_miss, 0.35);
  EXPECT_EQ(p.p_min, 0.12);
  EXPECT_EQ(p.p_max, 0.97);
  EXPECT_EQ(p.p_occupied, 0.80);
  const OccupancyGrid grid(p);
  EXPECT_NEAR(grid.WindowMax().x() - grid.WindowMin().x(), 20.0, 1e-12);
  EXPECT_NEAR(grid.WindowMax().z() - grid.WindowMin().z(), 4.0, 1e-12);
}

TEST(OccupancyGridTest, LogOddsUpdatesAlongARay) {
  OccupancyGrid grid(SmallGrid());
  const Eigen::Vector3d origin = C(0, 0, 0);
  const std::vector<Eigen::Vector3d> point = {C(10, 0, 0)};
  // Unknown space: probability 0.5, log-odds 0, not known.
  EXPECT_EQ(grid.OccupancyProbability(C(5, 0, 0)), 0.5);
  EXPECT_FALSE(grid.IsKnown(C(5, 0, 0)));
  grid.InsertRays(origin, point);
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  for (int x = 0; x < 10; ++x) {
    EXPECT_NEAR(grid.LogOdds(C(x, 0, 0)), miss, 1e-6) << x;
    EXPECT_TRUE(grid.IsKnown(C(x, 0, 0)));
  }
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), hit, 1e-6);
  EXPECT_NEAR(grid.OccupancyProbability(C(10, 0, 0)), 0.65, 1e-6);
  EXPECT_FALSE(grid.IsKnown(C(11, 0, 0)));
  EXPECT_FALSE(grid.IsOccupied(C(10, 0, 0)));  // 0.65 < 0.80
  grid.InsertRays(origin, point);
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), 2 * hit, 1e-6);  // p = 0.775, still free
  EXPECT_FALSE(grid.IsOccupied(C(10, 0, 0)));
  grid.InsertRays(origin, point);
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), 3 * hit, 1e-6);  // p = 0.865 > 0.80
  EXPECT_TRUE(grid.IsOccupied(C(10, 0, 0)));
  // Clamping.
  for (int i = 0; i < 20; ++i) grid.InsertRays(origin, point);
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), Logit(0.97), 1e-6);
  EXPECT_NEAR(grid.LogOdds(C(5, 0, 0)), Logit(0.12), 1e-6);
  EXPECT_NEAR(grid.OccupancyProbability(C(5, 0, 0)), 0.12, 1e-6);
}

TEST(OccupancyGridTest, HitThicknessFillsUnseenCellsBehindAHitOnly) {
  OccupancyGridParams params = SmallGrid();
  params.hit_thickness = 0.25;
  OccupancyGrid grid(params);
  const Eigen::Vector3d origin = C(0, 0, 0);
  // First observe cell 12 as free (a ray through it), then hit cell 10 from the same origin.
  grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(14, 0, 0)});
  grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(10, 0, 0)});
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), miss + hit, 1e-6);  // observed cells as before
  EXPECT_NEAR(grid.LogOdds(C(12, 0, 0)), miss, 1e-6);        // observed free: untouched
  // A fresh grid: the never-observed cells up to 0.25 m behind the hit get hits, stay unknown.
  OccupancyGrid fresh(params);
  for (int k = 0; k < 3; ++k) fresh.InsertRays(origin, std::vector<Eigen::Vector3d>{C(10, 0, 0)});
  for (int x : {11, 12}) {
    EXPECT_NEAR(fresh.LogOdds(C(x, 0, 0)), 3 * hit, 1e-6) << x;
    EXPECT_TRUE(fresh.IsOccupied(C(x, 0, 0))) << x;
    EXPECT_FALSE(fresh.IsKnown(C(x, 0, 0))) << x;
  }
  EXPECT_EQ(fresh.LogOdds(C(14, 0, 0)), 0.0);  // beyond the thickness
  // Seeing through an inferred cell later makes it known free space.
  fresh.InsertRays(C(11, 5, 0), std::vector<Eigen::Vector3d>{C(11, -5, 0)});
  EXPECT_TRUE(fresh.IsKnown(C(11, 0, 0)));
  EXPECT_NEAR(fresh.LogOdds(C(11, 0, 0)), 3 * hit + miss, 1e-6);
}

// A 1 m trunk seen three times from 3 m: with the trunk fill its whole inside is occupied (a
// hit_thickness of 0.5 m reaches only the front half of it), and nothing more outside it than
// without (where the rays that graze its sides run on for hit_thickness).
TEST(OccupancyGridTest, TrunkFillOccupiesTheUnseenInsideOfAThickTrunkOnly) {
  world_gen::WorldDescription world;
  world_gen::Cylinder trunk;
  trunk.id = 1;
  trunk.center_W = Eigen::Vector2d(3.0, 0.4);
  trunk.radius = 0.5;
  world.cylinders.push_back(trunk);
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  const std::vector<Eigen::Vector3d> frame =
      VoxelDownsample(testing::RenderDepthFrame(world, origin, 0.0, testing::CameraSpec{}), 0.1);
  std::vector<int> outside_occupied_by_mode;
  for (const double max_radius : {1.0, 0.0}) {
    OccupancyGridParams params;
    params.size_cells = Eigen::Vector3i(100, 60, 30);
    params.trunk_fill_max_radius = max_radius;
    OccupancyGrid grid(params, Eigen::Vector3d(3.0, 0.0, 1.0));
    for (int k = 0; k < 3; ++k) grid.InsertRays(origin, frame);
    // Cells of the layer at z = 1 m by their centre's distance to the trunk's axis.
    int inside = 0, inside_occupied = 0, outside_occupied = 0;
    for (int x = 20; x < 45; ++x) {
      for (int y = -8; y < 17; ++y) {
        const Eigen::Vector3d c = grid.CellCenter(Eigen::Vector3i(x, y, 10));
        const double r = (c.head<2>() - trunk.center_W).norm();
        if (r < trunk.radius - 0.1) {
          ++inside;
          inside_occupied += grid.IsOccupied(c) ? 1 : 0;
        } else if (r > trunk.radius + 0.15) {
          outside_occupied += grid.IsOccupied(c) ? 1 : 0;
        }
      }
    }
    ASSERT_GT(inside, 50);
    const double fraction = static_cast<double>(inside_occupied) / inside;
    if (max_radius > 0.0) {
      EXPECT_GT(fraction, 0.95);
    } else {
      EXPECT_LT(fraction, 0.8);
    }
    outside_occupied_by_mode.push_back(outside_occupied);
    // The far rim, 0.05 m inside, on the line through the axis.
    const Eigen::Vector3d axis(trunk.center_W.x(), trunk.center_W.y(), 1.0);
    const Eigen::Vector3d far_rim = axis + (axis - origin).normalized() * (trunk.radius - 0.05);
    EXPECT_EQ(grid.IsOccupied(far_rim), max_radius > 0.0);
    EXPECT_FALSE(grid.IsKnown(far_rim));
  }
  EXPECT_EQ(outside_occupied_by_mode[0], outside_occupied_by_mode[1]);
  EXPECT_LE(outside_occupied_by_mode[1], 5);
}

bool SameCells(const OccupancyGrid& a, const OccupancyGrid& b) {
  return std::equal(a.log_odds_storage().begin(), a.log_odds_storage().end(),
                    b.log_odds_storage().begin(), b.log_odds_storage().end()) &&
         std::equal(a.known_storage().begin(), a.known_storage().end(), b.known_storage().begin(),
                    b.known_storage().end());
}

// Marks made by one grid and applied to another with the same window are that grid's own
// InsertRays, bit for bit, whatever either grid holds: they have seen different scans first, so
// some cells behind the new hits are observed in one and not in the other (an inferred hit
// applies to unknown cells only).
TEST(OccupancyGridTest, MarksMadeByOneGridApplyToAnotherExactlyAsItsOwnInsert) {
  for (const bool stop_at_cleared : {false, true}) {
    OccupancyGridParams params = SmallGrid();
    params.hit_thickness = 0.3;
    params.miss_skip_distance = 0.2;
    params.stop_at_cleared = stop_at_cleared;
    const Eigen::Vector3d centre(2.0, 1.5, 1.0);
    canopy::Rng rng(77);
    auto scan = [&rng](int n) {
      std::vector<Eigen::Vector3d> points;
      for (int i = 0; i < n; ++i) {
        // Some points beyond the window (clipped rays) and beyond max_range.
        points.emplace_back(rng.Uniform(-2.0, 7.0), rng.Uniform(-2.0, 5.0), rng.Uniform(0.0, 2.5));
      }
      return points;
    };
    const Eigen::Vector3d o1(1.0, 1.2, 0.9), o2(3.1, 0.4, 1.3), o3(0.2, 2.5, 0.6);
    const std::vector<Eigen::Vector3d> seen_by_maker = scan(300), seen_by_others = scan(300);
    const std::vector<Eigen::Vector3d> shared = scan(400), later = scan(200);
    OccupancyGrid maker(params, centre), direct(params, centre), applied(params, centre);
    maker.InsertRays(o2, seen_by_maker);
    direct.InsertRays(o3, seen_by_others);
    applied.InsertRays(o3, seen_by_others);
    OccupancyGrid maker_before = maker;
    const ScanMarks marks = maker.MarkRays(o1, shared);
    EXPECT_TRUE(SameCells(maker, maker_before));  // MarkRays changes no cell
    ASSERT_EQ(marks.window_origin, applied.window_origin());
    ASSERT_TRUE(applied.ApplyScan(marks));
    direct.InsertRays(o1, shared);
    EXPECT_TRUE(SameCells(direct, applied)) << stop_at_cleared;
    EXPECT_EQ(direct.changed_region().min, applied.changed_region().min);
    EXPECT_EQ(direct.changed_region().max, applied.changed_region().max);
    // The grid that made them, too; and its scratch is clean for the next insert.
    maker_before.InsertRays(o1, shared);
    ASSERT_TRUE(maker.ApplyScan(marks));
    EXPECT_TRUE(SameCells(maker_before, maker));
    maker_before.InsertRays(o2, later);
    maker.InsertRays(o2, later);
    EXPECT_TRUE(SameCells(maker_before, maker));
    // Inferred hits fell on cells observed by one grid and not by the other, both ways: the
    // cases the marks must not decide by the maker's state.
    OccupancyGrid only_maker(params, centre), only_others(params, centre);
    only_maker.InsertRays(o2, seen_by_maker);
    only_others.InsertRays(o3, seen_by_others);
    int maker_observed = 0, others_observed = 0;
    for (std::size_t i = 0; i < marks.cells.size(); ++i) {
      if (marks.flags[i] != 3) continue;
      const bool a = only_maker.known_storage()[marks.cells[i]] != 0;
      const bool b = only_others.known_storage()[marks.cells[i]] != 0;
      maker_observed += a && !b;
      others_observed += b && !a;
    }
    EXPECT_GT(maker_observed, 0);
    EXPECT_GT(others_observed, 0);
  }
}

TEST(OccupancyGridTest, MarksOfAnotherWindowAreNotApplied) {
  const OccupancyGridParams params = SmallGrid();
  OccupancyGrid maker(params, Eigen::Vector3d(2.0, 1.5, 1.0));
  OccupancyGrid other(params, Eigen::Vector3d(2.15, 1.5, 1.0));  // one cell along x
  ASSERT_NE(maker.window_origin(), other.window_origin());
  const ScanMarks marks =
      maker.MarkRays(Eigen::Vector3d(1.0, 1.0, 1.0), std::vector<Eigen::Vector3d>{{3.0, 2.0, 1.2}});
  ASSERT_FALSE(marks.cells.empty());
  EXPECT_FALSE(other.ApplyScan(marks));
  EXPECT_TRUE(SameCells(other, OccupancyGrid(params, Eigen::Vector3d(2.15, 1.5, 1.0))));
  EXPECT_TRUE(other.changed_region().empty());
}

// A surface seen at cell 10, then rays that end a little behind it (a point resampled from a
// Gaussian, a grazing ray): without miss_skip_distance they carve the surface away, with it the
// cells within that distance of each ray's end keep their state.
TEST(OccupancyGridTest, MissSkipKeepsSurfacesBeforeARaysEnd) {
  const Eigen::Vector3d origin = C(0, 0, 0);
  for (double skip : {0.0, 0.2}) {
    OccupancyGridParams params = SmallGrid();
    params.miss_skip_distance = skip;
    OccupancyGrid grid(params);
    for (int k = 0; k < 4; ++k) grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(10, 0, 0)});
    ASSERT_TRUE(grid.IsOccupied(C(10, 0, 0)));
    for (int k = 0; k < 8; ++k) grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(11, 0, 0)});
    EXPECT_EQ(grid.IsOccupied(C(10, 0, 0)), skip > 0.0) << "skip " << skip;
    // Far from the end the ray still clears: cell 5 is 0.6 m before it.
    EXPECT_LT(grid.LogOdds(C(5, 0, 0)), 0.0) << "skip " << skip;
    EXPECT_TRUE(grid.IsOccupied(C(11, 0, 0)));
  }
}

// A never-observed cell (here inferred occupied behind a hit) lies within miss_skip_distance
// before a later ray's end: the ray still clears it, as it would any cell it crossed, while an
// observed surface in the same place keeps its hits.
TEST(OccupancyGridTest, MissSkipProtectsObservedCellsOnly) {
  OccupancyGridParams params = SmallGrid();
  params.miss_skip_distance = 0.2;
  params.hit_thickness = 0.3;
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  const Eigen::Vector3d origin = C(0, 0, 0);
  OccupancyGrid grid(params);
  // Three hits on cell 10 infer cells 11-13 occupied, never observed.
  for (int k = 0; k < 3; ++k) grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(10, 0, 0)});
  ASSERT_TRUE(grid.IsOccupied(C(12, 0, 0)));
  ASSERT_FALSE(grid.IsKnown(C(12, 0, 0)));
  // A ray from the side ends in cell (12, -1): cell 12 lies 0.1 m before its end.
  grid.InsertRays(C(12, 8, 0), std::vector<Eigen::Vector3d>{C(12, -1, 0)});
  EXPECT_TRUE(grid.IsKnown(C(12, 0, 0)));
  EXPECT_NEAR(grid.LogOdds(C(12, 0, 0)), 3 * hit + miss, 1e-6);
  EXPECT_FALSE(grid.IsOccupied(C(12, 0, 0)));
  // The same ray over the observed hit cell 10: kept.
  grid.InsertRays(C(10, 8, 0), std::vector<Eigen::Vector3d>{C(10, -1, 0)});
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), 3 * hit, 1e-6);
}

// Rays that returned nothing (free ends) clear every cell they cross, their end included, and
// hit nothing; within one scan a hit still wins over their misses.
TEST(OccupancyGridTest, FreeRaysOnlyClearAndHitsOfTheSameScanWin) {
  OccupancyGridParams params = SmallGrid();
  params.hit_thickness = 0.3;
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  OccupancyGrid grid(params);
  const Eigen::Vector3d origin = C(0, 5, 0);
  const std::vector<Eigen::Vector3d> hits{C(10, 5, 0)};
  const std::vector<Eigen::Vector3d> free_ends{C(18, 5, 0), C(18, 0, 0)};  // window: x < 20
  grid.InsertRays(origin, hits, free_ends);
  EXPECT_NEAR(grid.LogOdds(C(10, 5, 0)), hit, 1e-6);   // the hit wins over the free ray
  EXPECT_NEAR(grid.LogOdds(C(12, 5, 0)), miss, 1e-6);  // free ray beyond it: cleared, known
  EXPECT_TRUE(grid.IsKnown(C(12, 5, 0)));
  EXPECT_NEAR(grid.LogOdds(C(18, 5, 0)), miss, 1e-6);  // a free end is no hit
  EXPECT_NEAR(grid.LogOdds(C(18, 0, 0)), miss, 1e-6);
  EXPECT_FALSE(grid.IsKnown(C(19, 5, 0)));             // nothing beyond a free end
  // The same scan as hits alone: the cells past the hit are then unknown, inferred occupied.
  OccupancyGrid hits_only(params);
  hits_only.InsertRays(origin, hits);
  EXPECT_FALSE(hits_only.IsKnown(C(12, 5, 0)));
  EXPECT_NEAR(hits_only.LogOdds(C(12, 5, 0)), hit, 1e-6);
}

TEST(OccupancyGridTest, OccupiedDistanceToTheNearestOccupiedCellCentreCapped) {
  OccupancyGrid grid(SmallGrid());
  const Eigen::Vector3d origin = C(0, 0, 0);
  for (int k = 0; k < 3; ++k) grid.InsertRays(origin, std::vector<Eigen::Vector3d>{C(10, 5, 5)});
  ASSERT_TRUE(grid.IsOccupied(C(10, 5, 5)));
  const Eigen::Vector3d p = C(10, 5, 5) + Eigen::Vector3d(0.13, -0.21, 0.04);
  EXPECT_NEAR(grid.OccupiedDistance(p, 0.5), Eigen::Vector3d(0.13, -0.21, 0.04).norm(), 1e-12);
  EXPECT_NEAR(grid.OccupiedDistance(p, 0.2), 0.2, 1e-12);  // nothing within the cap
  EXPECT_NEAR(grid.OccupiedDistance(C(30, 20, 10), 0.4), 0.4, 1e-12);
  // Outside the window (unknown cells) nothing is occupied.
  EXPECT_NEAR(grid.OccupiedDistance(Eigen::Vector3d(-50, -50, -50), 0.3), 0.3, 1e-12);
}

// Against the nearest of all occupied cells, on a wrapped window (moved after the inserts) and
// at points near and beyond its faces.
TEST(OccupancyGridTest, OccupiedDistanceEqualsTheNearestOfAllOccupiedCells) {
  OccupancyGrid grid(SmallGrid(), Eigen::Vector3d(2.0, 1.5, 1.0));
  canopy::Rng rng(31);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 400; ++i) {
    points.emplace_back(rng.Uniform(0.0, 4.0), rng.Uniform(0.0, 3.0), rng.Uniform(0.0, 2.0));
  }
  for (int k = 0; k < 3; ++k) grid.InsertRays(Eigen::Vector3d(2.0, 1.5, 1.0), points);
  grid.Recenter(Eigen::Vector3d(2.73, 1.18, 1.31));
  const std::vector<Eigen::Vector3i> occupied = grid.OccupiedCells();
  ASSERT_GT(occupied.size(), 50u);
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-0.5, 5.5), rng.Uniform(-0.5, 4.0), rng.Uniform(-0.5, 3.0));
    const double cap = rng.Uniform(0.05, 0.6);
    double best2 = cap * cap;
    for (const Eigen::Vector3i& cell : occupied) {
      best2 = std::min(best2, (grid.CellCenter(cell) - p).squaredNorm());
    }
    ASSERT_EQ(grid.OccupiedDistance(p, cap), std::sqrt(best2)) << p.transpose() << " cap " << cap;
  }
}

// On a wrapped window, the per-axis storage offsets put every window cell at its own storage
// index (a bijection onto the storage) and are -1 just outside on each side.
TEST(OccupancyGridTest, StorageOffsetsMapTheWindowOntoTheStorage) {
  OccupancyGrid grid(SmallGrid(), Eigen::Vector3d(0.37, -0.52, 0.11));
  grid.Recenter(Eigen::Vector3d(1.23, 0.81, -0.34));
  const Eigen::Vector3i n = grid.size_cells();
  const Eigen::Vector3i o = grid.window_origin();
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(grid.StorageOffset(a, o[a] - 1), -1);
    EXPECT_EQ(grid.StorageOffset(a, o[a] + n[a]), -1);
  }
  std::vector<int> seen(static_cast<std::size_t>(n.prod()), 0);
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i c = o + Eigen::Vector3i(x, y, z);
        const int index = grid.StorageOffset(0, c.x()) + grid.StorageOffset(1, c.y()) +
                          grid.StorageOffset(2, c.z());
        ASSERT_EQ(index, grid.StorageIndex(c));
        ASSERT_GE(index, 0);
        ASSERT_LT(index, n.prod());
        ++seen[static_cast<std::size_t>(index)];
      }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int k) { return k == 1; }));
}

TEST(OccupancyGridTest, EachCellOnceAndHitsWinWithinOneInsert) {
  OccupancyGrid grid(SmallGrid());
  const Eigen::Vector3d origin = C(0, 5, 5);
  // Three rays through the same cells; one ends at (5, 5, 5), another passes through it.
  const std::vector<Eigen::Vector3d> points = {C(5, 5, 5), C(12, 5, 5), C(12, 5, 5)};
  grid.InsertRays(origin, points);
  EXPECT_NEAR(grid.LogOdds(C(5, 5, 5)), Logit(0.65), 1e-6);   // hit wins over two misses
  EXPECT_NEAR(grid.LogOdds(C(3, 5, 5)), Logit(0.35), 1e-6);   // one miss, not three
  EXPECT_NEAR(grid.LogOdds(C(12, 5, 5)), Logit(0.65), 1e-6);  // one hit, not two
}

TEST(OccupancyGridTest, LongRaysAreCutAtMaxRangeAndOnlyMiss) {
  OccupancyGridParams params = SmallGrid();
  params.max_range = 1.0;
  OccupancyGrid grid(params);
  grid.InsertRays(C(0, 0, 0), std::vector<Eigen::Vector3d>{C(30, 0, 0)});
  EXPECT_NEAR(grid.LogOdds(C(9, 0, 0)), Logit(0.35), 1e-6);
  EXPECT_NEAR(grid.LogOdds(C(10, 0, 0)), Logit(0.35), 1e-6);  // x = 1.05: the cut end, a miss
  EXPECT_FALSE(grid.IsKnown(C(11, 0, 0)));
  EXPECT_EQ(grid.LogOdds(C(30, 0, 0)), 0.0);
}

TEST(OccupancyGridTest, RaysAreClippedToTheWindow) {
  OccupancyGrid grid(SmallGrid());  // x cells [-20, 20), y [-15, 15), z [-10, 10)
  EXPECT_EQ(grid.window_origin(), Eigen::Vector3i(-20, -15, -10));
  // From inside to a point outside: misses up to the border, no hit.
  grid.InsertRays(C(15, 0, 0), std::vector<Eigen::Vector3d>{C(25, 0, 0)});
  EXPECT_NEAR(grid.LogOdds(C(19, 0, 0)), Logit(0.35), 1e-6);
  EXPECT_FALSE(grid.InMap(C(20, 0, 0)));
  // From outside to a point inside: misses from the border on, hit at the end.
  grid.InsertRays(C(-25, 1, 0), std::vector<Eigen::Vector3d>{C(-15, 1, 0)});
  EXPECT_NEAR(grid.LogOdds(C(-20, 1, 0)), Logit(0.35), 1e-6);
  EXPECT_NEAR(grid.LogOdds(C(-15, 1, 0)), Logit(0.65), 1e-6);
  // Entirely outside: nothing.
  grid.InsertRays(C(-25, 100, 0), std::vector<Eigen::Vector3d>{C(-15, 100, 0)});
  int known = 0;
  for (auto k : grid.known_storage()) known += k;
  EXPECT_EQ(known, 5 + 6);  // cells 15..19, and -20..-15
}

TEST(OccupancyGridTest, RecenterKeepsWhatStaysInsideAndResetsWhatLeaves) {
  OccupancyGrid grid(SmallGrid());
  Rng rng(3);
  // Occupy random cells (three zero-length hits each).
  std::vector<Eigen::Vector3i> cells;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3i c(-20 + static_cast<int>(rng.UniformIndex(40)),
                            -15 + static_cast<int>(rng.UniformIndex(30)),
                            -10 + static_cast<int>(rng.UniformIndex(20)));
    cells.push_back(c);
    for (int k = 0; k < 3; ++k) {
      grid.InsertRays(grid.CellCenter(c), std::vector<Eigen::Vector3d>{grid.CellCenter(c)});
    }
  }
  // Snapshot of the whole old window.
  const Eigen::Vector3i old_origin = grid.window_origin();
  std::vector<double> before;
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) before.push_back(grid.CellLogOdds(old_origin + Eigen::Vector3i(x, y, z)));
  const std::uint64_t version = grid.window_version();
  for (const Eigen::Vector3d& shift :
       {Eigen::Vector3d(0.73, -0.41, 0.22), Eigen::Vector3d(-1.5, 0.9, -0.6),
        Eigen::Vector3d(2.0, 2.0, 0.0)}) {
    const Eigen::Vector3d centre = Eigen::Vector3d(0.05, 0.05, 0.05) + shift;
    OccupancyGrid moved = grid;
    moved.Recenter(centre);
    EXPECT_GT(moved.window_version(), version);
    EXPECT_EQ(moved.window_origin(), moved.CellIndex(centre) - Eigen::Vector3i(20, 15, 10));
    int kept = 0;
    for (int z = 0; z < 20; ++z) {
      for (int y = 0; y < 30; ++y) {
        for (int x = 0; x < 40; ++x) {
          const Eigen::Vector3i g = moved.window_origin() + Eigen::Vector3i(x, y, z);
          const Eigen::Vector3i old_off = g - old_origin;
          const bool was_inside = (old_off.array() >= 0).all() &&
                                  (old_off.array() < Eigen::Array3i(40, 30, 20)).all();
          const double expected =
              was_inside ? before[old_off.x() + 40 * (old_off.y() + 30 * old_off.z())] : 0.0;
          ASSERT_EQ(moved.CellLogOdds(g), expected) << g.transpose();
          if (!was_inside) {
            ASSERT_FALSE(moved.CellKnown(g));
          }
          if (was_inside && expected != 0.0) ++kept;
        }
      }
    }
    EXPECT_GT(kept, 0);
    // Moving back does not restore what left.
    moved.Recenter(Eigen::Vector3d(0.05, 0.05, 0.05));
    EXPECT_EQ(moved.window_origin(), old_origin);
  }
  // A move by more than the window clears everything.
  OccupancyGrid far = grid;
  far.Recenter(Eigen::Vector3d(100.0, 0.0, 0.0));
  EXPECT_TRUE(far.OccupiedCells().empty());
  // Cells inserted after moving land in the right place.
  far.InsertRays(Eigen::Vector3d(100.05, 0.05, 0.05),
                 std::vector<Eigen::Vector3d>{Eigen::Vector3d(100.55, 0.05, 0.05)});
  EXPECT_NEAR(far.LogOdds(Eigen::Vector3d(100.55, 0.05, 0.05)), Logit(0.65), 1e-6);
  EXPECT_NEAR(far.LogOdds(Eigen::Vector3d(100.25, 0.05, 0.05)), Logit(0.35), 1e-6);
}

// The lattice read equals the point query exactly, on a moved (wrapped) window, for stacks that
// start below it, end above it, and columns outside it in x or y.
TEST(OccupancyGridTest, ProbabilityLatticeEqualsThePointQuery) {
  OccupancyGrid grid(SmallGrid(), Eigen::Vector3d(0.37, -0.52, 0.11));
  grid.Recenter(Eigen::Vector3d(1.23, 0.81, -0.34));
  Rng rng(11);
  const Eigen::Vector3d lo = grid.WindowMin();
  const Eigen::Vector3d hi = grid.WindowMax();
  auto uniform = [&](double a, double b) { return rng.Uniform(a, b); };
  for (int r = 0; r < 40; ++r) {
    const Eigen::Vector3d origin(uniform(lo.x(), hi.x()), uniform(lo.y(), hi.y()),
                                 uniform(lo.z(), hi.z()));
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 200; ++i) {
      points.emplace_back(uniform(lo.x(), hi.x()), uniform(lo.y(), hi.y()),
                          uniform(lo.z(), hi.z()));
    }
    grid.InsertRays(origin, points);
  }
  const double res = grid.resolution();
  int inside = 0;
  int distinct = 0;
  for (int t = 0; t < 60; ++t) {
    // Lattice origins up to a metre beyond the window on every side, stacks reaching well past
    // it (offsets up to +-40 cells, 4 m, each way).
    const Eigen::Vector3d p0(uniform(lo.x() - 1.0, hi.x() + 1.0),
                             uniform(lo.y() - 1.0, hi.y() + 1.0),
                             uniform(lo.z() - 1.0, hi.z() + 1.0));
    std::vector<LatticeStack> stacks;
    std::size_t total = 0;
    for (int k = 0; k < 50; ++k) {
      LatticeStack st;
      st.i = static_cast<std::int16_t>(static_cast<int>(rng.UniformIndex(81)) - 40);
      st.j = static_cast<std::int16_t>(static_cast<int>(rng.UniformIndex(81)) - 40);
      st.l_begin = static_cast<std::int16_t>(static_cast<int>(rng.UniformIndex(41)) - 20);
      st.l_count = static_cast<std::uint16_t>(1 + rng.UniformIndex(60));
      stacks.push_back(st);
      total += st.l_count;
    }
    std::vector<double> out(total, -1.0);
    grid.OccupancyProbabilityLattice(p0, res, stacks, out.data());
    std::vector<float> log_odds(total, -1.0f);
    ASSERT_TRUE(grid.OccupancyLogOddsLattice(p0, res, stacks, log_odds.data()));
    std::size_t v = 0;
    for (const LatticeStack& st : stacks) {
      for (int l = st.l_begin; l < st.l_begin + st.l_count; ++l, ++v) {
        const Eigen::Vector3d p(p0.x() + st.i * res, p0.y() + st.j * res, p0.z() + l * res);
        ASSERT_EQ(out[v], grid.OccupancyProbability(p)) << p.transpose();
        ASSERT_EQ(log_odds[v], grid.LogOdds(p)) << p.transpose();
        ASSERT_EQ(ProbabilityOfLogOdds(log_odds[v]), out[v]) << p.transpose();
        if (grid.InMap(p)) ++inside;
        if (out[v] != 0.5) ++distinct;
      }
    }
  }
  EXPECT_GT(inside, 2000);  // of about 90,000 reads
  EXPECT_GT(distinct, 1000);
}

// One ray on a moved (wrapped) window updates exactly the cells of TraverseCells: the miss
// cells and the hit cell at its end, each once; the walk that keeps the storage index as it
// steps must visit the same cells in every direction, across the storage wrap.
TEST(OccupancyGridTest, ARayUpdatesExactlyTheCellsOfTraverseCells) {
  OccupancyGrid moved(SmallGrid(), Eigen::Vector3d(0.37, -0.52, 0.11));
  moved.Recenter(Eigen::Vector3d(1.23, 0.81, -0.34));
  const Eigen::Vector3d lo = moved.WindowMin().array() + 1e-3;
  const Eigen::Vector3d hi = moved.WindowMax().array() - 1e-3;
  Rng rng(5);
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  for (int r = 0; r < 200; ++r) {
    Eigen::Vector3d a;
    Eigen::Vector3d b;
    for (int k = 0; k < 3; ++k) {
      a[k] = rng.Uniform(lo[k], hi[k]);
      b[k] = rng.Uniform(lo[k], hi[k]);
    }
    if (r % 4 == 0) b.z() = a.z();  // also level and axis-aligned rays
    if (r % 8 == 0) b.y() = a.y();
    if ((b - a).norm() > moved.params().max_range) continue;
    OccupancyGrid grid = moved;
    grid.InsertRays(a, std::vector<Eigen::Vector3d>{b});
    // The segment InsertRays walks: clipped to [0, 1] inside the window, i.e. a + 1 (b - a).
    const Eigen::Vector3d end = a + 1.0 * (b - a);
    std::set<std::tuple<int, int, int>> expected;
    Eigen::Vector3i last;
    TraverseCells(a, end, grid.resolution(), [&](const Eigen::Vector3i& c) {
      expected.insert({c.x(), c.y(), c.z()});
      last = c;
    });
    std::set<std::tuple<int, int, int>> updated;
    const Eigen::Vector3i o = grid.window_origin();
    const Eigen::Vector3i n = grid.size_cells();
    for (int z = 0; z < n.z(); ++z) {
      for (int y = 0; y < n.y(); ++y) {
        for (int x = 0; x < n.x(); ++x) {
          const Eigen::Vector3i c = o + Eigen::Vector3i(x, y, z);
          if (!grid.CellKnown(c)) continue;
          updated.insert({c.x(), c.y(), c.z()});
          ASSERT_NEAR(grid.CellLogOdds(c), c == last ? hit : miss, 1e-6) << c.transpose();
        }
      }
    }
    ASSERT_EQ(updated, expected) << "ray " << r;
  }
}

// stop_at_cleared: each ray is walked from its end back to the sensor and stops at the first
// cell an earlier ray of the scan cleared (a hit cell of another ray is crossed). Checked
// against that rule applied to TraverseCells, on fans of rays from one origin on a wrapped
// window; the fans are dense enough that rays do stop early.
TEST(OccupancyGridTest, StopAtClearedEndsEachRayAtTheFirstCellAnEarlierRayCleared) {
  OccupancyGridParams params = SmallGrid();
  params.stop_at_cleared = true;
  OccupancyGrid moved(params, Eigen::Vector3d(0.37, -0.52, 0.11));
  moved.Recenter(Eigen::Vector3d(1.23, 0.81, -0.34));
  const double hit = Logit(0.65);
  const double miss = Logit(0.35);
  Rng rng(11);
  int stopped_early = 0;
  for (int scan = 0; scan < 20; ++scan) {
    const Eigen::Vector3d origin =
        moved.WindowMin() + Eigen::Vector3d(2.0, 1.5, 1.0) +
        Eigen::Vector3d(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3));
    std::vector<Eigen::Vector3d> points;
    for (int r = 0; r < 60; ++r) {
      const double yaw = rng.Uniform(-0.4, 0.4);
      const double pitch = rng.Uniform(-0.3, 0.3);
      const double range = rng.Uniform(0.5, 1.4);
      points.push_back(origin + range * Eigen::Vector3d(std::cos(pitch) * std::cos(yaw),
                                                        std::cos(pitch) * std::sin(yaw),
                                                        std::sin(pitch)));
    }
    OccupancyGrid grid = moved;
    grid.InsertRays(origin, points);
    // The rule, on global cells: 1 cleared, 2 hit.
    std::map<std::tuple<int, int, int>, int> flag;
    for (const Eigen::Vector3d& p : points) {
      bool first = true;
      bool stop = false;
      TraverseCells(p, origin, grid.resolution(), [&](const Eigen::Vector3i& c) {
        if (stop) return;
        int& f = flag[{c.x(), c.y(), c.z()}];
        if (first) {
          f = 2;
          first = false;
        } else if (f == 1) {
          stop = true;
        } else if (f == 0) {
          f = 1;
        }
      });
      // A ray that stopped left cells of its own walk untouched.
      bool all_walked = true;
      TraverseCells(p, origin, grid.resolution(), [&](const Eigen::Vector3i& c) {
        all_walked = all_walked && flag.count({c.x(), c.y(), c.z()}) > 0;
      });
      if (!all_walked) ++stopped_early;
    }
    const Eigen::Vector3i o = grid.window_origin();
    const Eigen::Vector3i n = grid.size_cells();
    std::size_t known = 0;
    for (int z = 0; z < n.z(); ++z) {
      for (int y = 0; y < n.y(); ++y) {
        for (int x = 0; x < n.x(); ++x) {
          const Eigen::Vector3i c = o + Eigen::Vector3i(x, y, z);
          const auto it = flag.find({c.x(), c.y(), c.z()});
          const int f = it == flag.end() ? 0 : it->second;
          ASSERT_EQ(grid.CellKnown(c), f != 0) << "scan " << scan << " cell " << c.transpose();
          if (f == 0) continue;
          ++known;
          ASSERT_NEAR(grid.CellLogOdds(c), f == 2 ? hit : miss, 1e-6) << c.transpose();
        }
      }
    }
    ASSERT_EQ(known, flag.size());
  }
  EXPECT_GT(stopped_early, 100);  // of 1200 rays
}

TEST(OccupancyGridTest, TracksTheRegionWhoseOccupancyFlipped) {
  OccupancyGrid grid(SmallGrid());
  EXPECT_TRUE(grid.changed_region().empty());
  const std::vector<Eigen::Vector3d> p = {C(8, 2, 1)};
  grid.InsertRays(C(0, 0, 0), p);
  grid.InsertRays(C(0, 0, 0), p);
  EXPECT_TRUE(grid.changed_region().empty());  // misses on unknown (free) cells flip nothing
  grid.InsertRays(C(0, 0, 0), p);
  ASSERT_FALSE(grid.changed_region().empty());
  EXPECT_EQ(grid.changed_region().min, Eigen::Vector3i(8, 2, 1));
  EXPECT_EQ(grid.changed_region().max, Eigen::Vector3i(8, 2, 1));
  const CellBox taken = grid.TakeChangedRegion();
  EXPECT_FALSE(taken.empty());
  EXPECT_TRUE(grid.changed_region().empty());
  EXPECT_EQ(grid.OccupiedCells(), std::vector<Eigen::Vector3i>{Eigen::Vector3i(8, 2, 1)});
}

TEST(OccupancyGridTest, RejectsBadParams) {
  OccupancyGridParams p;
  p.resolution = 0.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = OccupancyGridParams{};
  p.p_hit = 0.4;
  EXPECT_THROW(OccupancyGrid{p}, std::invalid_argument);
  p = OccupancyGridParams{};
  p.size_cells = Eigen::Vector3i(1, 10, 10);
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = OccupancyGridParams{};
  p.p_occupied = 0.99;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  EXPECT_NO_THROW(OccupancyGridParams{}.Validate());
}

}  // namespace
}  // namespace canopy::planner::mapping
