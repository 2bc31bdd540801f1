#include "planner/active_sensing/perception.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/random.h"
#include "planner/mapping/occupancy_grid.h"
#include "test_support/test_maps.h"
#include "world_gen/generators.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kLn2 = std::numbers::ln2;

// A 0.1 m map with structure: a forest (world seed `forest_seed`) seen free for x < seen_x,
// occupied at the trunks, unknown beyond, and `num_noisy` random cells of random probability.
testing::DenseOccupancy NoisyForestMap(std::uint64_t forest_seed, double seen_x, int num_noisy,
                                       Rng* rng) {
  world_gen::ForestParams forest;
  forest.area_min = Eigen::Vector2d(-8.0, -8.0);
  forest.area_max = Eigen::Vector2d(8.0, 8.0);
  forest.num_trees = 40;
  forest.start_W = Eigen::Vector3d(-10.0, 0.0, 1.0);
  forest.goal_W = Eigen::Vector3d(10.0, 0.0, 1.0);
  const world_gen::GeneratedWorld world = world_gen::GenerateForest(forest, forest_seed);
  testing::DenseOccupancy map = testing::ForestMap(world.world, Eigen::Vector3d(-9.0, -9.0, 0.0),
                                                   Eigen::Vector3d(9.0, 9.0, 3.0), 0.1, seen_x);
  for (int n = 0; n < num_noisy; ++n) {
    map.Set(static_cast<int>(rng->UniformIndex(static_cast<std::uint64_t>(map.size(0)))),
            static_cast<int>(rng->UniformIndex(static_cast<std::uint64_t>(map.size(1)))),
            static_cast<int>(rng->UniformIndex(static_cast<std::uint64_t>(map.size(2)))),
            rng->Uniform());
  }
  return map;
}

// An occupancy grid of `size` cells around `center_W` after `num_scans` scans of 300 random
// points from random origins at 1 m.
mapping::OccupancyGrid ScannedGrid(const Eigen::Vector3i& size, const Eigen::Vector3d& center_W,
                                   int num_scans, Rng* rng) {
  mapping::OccupancyGridParams params;
  params.size_cells = size;
  mapping::OccupancyGrid grid(params, center_W);
  for (int r = 0; r < num_scans; ++r) {
    const Eigen::Vector3d origin(rng->Uniform(-2.0, 2.0), rng->Uniform(-2.0, 2.0), 1.0);
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 300; ++i) {
      points.emplace_back(rng->Uniform(-6.0, 6.0), rng->Uniform(-6.0, 6.0), rng->Uniform(0.0, 3.0));
    }
    grid.InsertRays(origin, points);
  }
  return grid;
}

TEST(PerceptionTest, CellEntropyValues) {
  EXPECT_NEAR(CellEntropy(0.5), kLn2, 1e-15);
  EXPECT_EQ(CellEntropy(0.0), 0.0);
  EXPECT_EQ(CellEntropy(1.0), 0.0);
  EXPECT_NEAR(CellEntropy(0.12), -0.12 * std::log(0.12) - 0.88 * std::log(0.88), 1e-15);
  EXPECT_NEAR(CellEntropy(0.97), CellEntropy(0.03), 1e-15);
}

TEST(PerceptionTest, CameraValidateAndVerticalFov) {
  CameraFrustum camera;
  EXPECT_NO_THROW(camera.Validate());
  // 60 deg horizontal, 4:3: tan(v/2) = tan(30 deg) * 3 / 4.
  EXPECT_NEAR(std::tan(0.5 * camera.VerticalFov()), std::tan(kPi / 6.0) * 0.75, 1e-12);
  camera.aspect_ratio = 0.0;
  EXPECT_THROW(camera.Validate(), std::invalid_argument);
  camera = CameraFrustum{};
  camera.horizontal_fov = kPi;
  EXPECT_THROW(camera.Validate(), std::invalid_argument);
  EXPECT_THROW(FrustumCellTable(CameraFrustum{}, 0.0), std::invalid_argument);
  EXPECT_THROW(FrustumCellTable(CameraFrustum{}, 0.1, 4), std::invalid_argument);
}

TEST(PerceptionTest, InFrustumMatchesGeometry) {
  const double tan_h = std::tan(kPi / 6.0);
  const double tan_v = 0.75 * tan_h;
  // Straight ahead inside; behind, beyond depth, outside the side or top faces outside.
  EXPECT_TRUE(InFrustum(2.0, 0.0, 0.0, 1.0, 0.0, 5.0, tan_h, tan_v));
  EXPECT_FALSE(InFrustum(-2.0, 0.0, 0.0, 1.0, 0.0, 5.0, tan_h, tan_v));
  EXPECT_FALSE(InFrustum(5.1, 0.0, 0.0, 1.0, 0.0, 5.0, tan_h, tan_v));
  EXPECT_FALSE(InFrustum(2.0, 1.2, 0.0, 1.0, 0.0, 5.0, tan_h, tan_v));  // 1.2 > 2 tan 30 = 1.155
  EXPECT_TRUE(InFrustum(2.0, 1.1, 0.0, 1.0, 0.0, 5.0, tan_h, tan_v));
  EXPECT_FALSE(InFrustum(2.0, 0.0, 0.9, 1.0, 0.0, 5.0, tan_h, tan_v));  // 0.9 > 0.866
  // Yawed by 90 deg: +y is ahead.
  EXPECT_TRUE(InFrustum(0.0, 2.0, 0.0, 0.0, 1.0, 5.0, tan_h, tan_v));
  EXPECT_FALSE(InFrustum(2.0, 0.0, 0.0, 0.0, 1.0, 5.0, tan_h, tan_v));
}

TEST(PerceptionTest, InFrustumHorizontallyIsInFrustumWithoutTheHeightTest) {
  const double tan_h = std::tan(kPi / 6.0);
  const double c = std::cos(0.4), s = std::sin(0.4);
  double f = -1.0;
  // Ahead and level: inside, f the forward distance.
  EXPECT_TRUE(InFrustumHorizontally(2.0, 0.5, c, s, 5.0, tan_h, &f));
  EXPECT_DOUBLE_EQ(f, 2.0 * c + 0.5 * s);
  // Behind: outside, f still written (negative).
  EXPECT_FALSE(InFrustumHorizontally(-2.0, 0.0, c, s, 5.0, tan_h, &f));
  EXPECT_DOUBLE_EQ(f, -2.0 * c);
  // Beyond the depth and outside a side face: outside.
  EXPECT_FALSE(InFrustumHorizontally(5.5, 2.0, c, s, 5.0, tan_h, &f));
  EXPECT_FALSE(InFrustumHorizontally(0.0, 2.0, c, s, 5.0, tan_h, &f));
  // Over a lattice of offsets and heights: InFrustum is these terms and |dz| <= f tan_v.
  const double tan_v = 0.75 * tan_h;
  int inside = 0;
  for (int i = -60; i <= 60; ++i) {
    for (int j = -60; j <= 60; ++j) {
      const double dx = 0.1 * i, dy = 0.1 * j;
      const bool horizontal = InFrustumHorizontally(dx, dy, c, s, 5.0, tan_h, &f);
      for (int l = -30; l <= 30; l += 3) {
        const double dz = 0.1 * l;
        const bool expected = horizontal && std::abs(dz) <= f * tan_v;
        ASSERT_EQ(InFrustum(dx, dy, dz, c, s, 5.0, tan_h, tan_v), expected)
            << i << " " << j << " " << l;
        inside += expected ? 1 : 0;
      }
    }
  }
  EXPECT_GT(inside, 1000);
}

TEST(PerceptionTest, AllUnknownFrustumEntropyIsCellsTimesLn2) {
  const CameraFrustum camera;
  const double res = 0.1;
  const testing::UniformOccupancy unknown(res, 0.5);
  const FrustumCellTable table(camera, res, 360);
  const Eigen::Vector3d p(0.37, -1.21, 1.05);
  const PerceptionCache cache = BuildPerceptionCache(table, unknown, p);
  // The frustum volume 4/3 D^3 tan(h/2) tan(v/2) over the cell volume.
  const double tan_h = std::tan(0.5 * camera.horizontal_fov);
  const double tan_v = std::tan(0.5 * camera.VerticalFov());
  const double expected_cells =
      4.0 / 3.0 * std::pow(camera.max_depth, 3) * tan_h * tan_v / (res * res * res);
  for (int g : {0, 17, 90, 179, 180, 271, 359}) {
    int cells = 0;
    const double direct = DirectPerceptionValue(unknown, camera, p, table.BinYaw(g), &cells);
    EXPECT_EQ(cells, table.CellsInFrustum(g)) << "bin " << g;
    EXPECT_NEAR(direct, cells * kLn2, 1e-9 * direct);
    EXPECT_NEAR(cache.BinValue(g), cells * kLn2, 1e-9 * direct) << "bin " << g;
    EXPECT_NEAR(cells, expected_cells, 0.03 * expected_cells);
  }
  EXPECT_NEAR(table.MeanCellsInFrustum(), expected_cells, 0.03 * expected_cells);
}

// The table's box holds every stack and is the tightest such box; its reach is the frustum's.
TEST(PerceptionTest, TableLatticeBoxHoldsEveryStack) {
  const CameraFrustum camera;
  const double res = 0.1;
  const FrustumCellTable table(camera, res, 360);
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(1000);
  Eigen::Vector3i hi = Eigen::Vector3i::Constant(-1000);
  for (const LatticeStack& s : table.stacks()) {
    lo = lo.cwiseMin(Eigen::Vector3i(s.i, s.j, s.l_begin));
    hi = hi.cwiseMax(Eigen::Vector3i(s.i, s.j, s.l_begin + s.l_count - 1));
  }
  EXPECT_EQ(table.lattice_min(), lo);
  EXPECT_EQ(table.lattice_max(), hi);
  // Horizontally between the depth and the far corners' distance, D / cos(hfov / 2); vertically
  // up to D tan(vfov / 2), in steps.
  const double far_corner = camera.max_depth / std::cos(0.5 * camera.horizontal_fov) / res;
  const double top = camera.max_depth * std::tan(0.5 * camera.VerticalFov()) / res;
  for (int a = 0; a < 2; ++a) {
    EXPECT_GE(hi[a], static_cast<int>(camera.max_depth / res) - 1) << a;
    EXPECT_LE(hi[a], static_cast<int>(std::ceil(far_corner))) << a;
    EXPECT_LE(-lo[a], static_cast<int>(std::ceil(far_corner))) << a;
  }
  EXPECT_LE(hi.z(), static_cast<int>(std::ceil(top)));
  EXPECT_GE(hi.z(), static_cast<int>(top) - 1);
  EXPECT_LE(-lo.z(), static_cast<int>(std::ceil(top)));
}

// A map with structure: a forest with seen-free, occupied and unknown cells, and random noise.
TEST(PerceptionTest, CacheEqualsDirectComputationAtBinYaws) {
  Rng rng(11);
  const double res = 0.1;
  const testing::DenseOccupancy map = NoisyForestMap(3, 0.5, 2000, &rng);
  const CameraFrustum camera;
  const FrustumCellTable table(camera, res, 360);
  const Eigen::Vector3d p(0.43, 0.18, 1.02);
  const PerceptionCache cache = BuildPerceptionCache(table, map, p);
  double lowest = 1e300;
  double highest = 0.0;
  for (int g = 0; g < 360; g += 7) {
    const double direct = DirectPerceptionValue(map, camera, p, table.BinYaw(g));
    EXPECT_NEAR(cache.BinValue(g), direct, 1e-9 * direct) << "bin " << g;
    // Value() at a bin yaw is the bin value.
    EXPECT_NEAR(cache.Value(table.BinYaw(g)), cache.BinValue(g), 1e-9 * direct);
    lowest = std::min(lowest, direct);
    highest = std::max(highest, direct);
  }
  // Looking back at the seen half (x < 0.5) has clearly less entropy than looking ahead.
  EXPECT_LT(lowest, 0.6 * highest);
  EXPECT_GT(cache.Value(0.0), cache.Value(kPi - 0.01));
}

// The grid's map as probabilities only (no log-odds lattice): the cache's other path.
class ProbabilitiesOnly : public OccupancyQuery {
 public:
  explicit ProbabilitiesOnly(const mapping::OccupancyGrid& grid) : grid_(grid) {}
  double OccupancyProbability(const Eigen::Vector3d& p_W) const override {
    return grid_.OccupancyProbability(p_W);
  }
  void OccupancyProbabilityLattice(const Eigen::Vector3d& p0, double spacing,
                                   std::span<const LatticeStack> stacks,
                                   double* out) const override {
    grid_.OccupancyProbabilityLattice(p0, spacing, stacks, out);
  }
  double resolution() const override { return grid_.resolution(); }
  bool InMap(const Eigen::Vector3d& p_W) const override { return grid_.InMap(p_W); }

 private:
  const mapping::OccupancyGrid& grid_;
};

// A grid's cache, read as log-odds, equals the one read as probabilities bit for bit.
TEST(PerceptionTest, CacheFromLogOddsEqualsTheCacheFromProbabilities) {
  Rng rng(23);
  const mapping::OccupancyGrid grid =
      ScannedGrid(Eigen::Vector3i(120, 110, 40), Eigen::Vector3d(0.3, -0.2, 1.0), 30, &rng);
  const FrustumCellTable table(CameraFrustum{}, grid.resolution(), 360);
  const ProbabilitiesOnly probabilities(grid);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.43, 0.18, 1.02), Eigen::Vector3d(-4.0, 3.0, 1.5)}) {
    const PerceptionCache a = BuildPerceptionCache(table, grid, p);
    const PerceptionCache b = BuildPerceptionCache(table, probabilities, p);
    ASSERT_EQ(a.bin_values(), b.bin_values());
    EXPECT_NE(a.BinValue(0), a.BinValue(180));  // the map is not uniform
  }
}

// A swarm's caches from one read of the map: each camera's cache equals the one built alone at
// its position snapped to the shared lattice, and at the first camera to the bit.
TEST(PerceptionTest, EntropyColumnsGiveEachCameraItsCacheAtTheSnappedPosition) {
  Rng rng(13);
  const double res = 0.1;
  const testing::DenseOccupancy map = NoisyForestMap(4, 0.0, 4000, &rng);
  const FrustumCellTable table(CameraFrustum{}, res, 360);
  // Off the lattice of the first camera by up to 0.04 m. The map's cell boundaries lie at
  // multiples of 0.1 m, and every point of the shared lattice lies 0.02 m or more inside its
  // cell, so both ways of computing a lattice point read the same cell.
  const std::vector<Eigen::Vector3d> cameras = {
      {0.43, 0.18, 1.02}, {1.64, -1.21, 1.05}, {-0.75, 2.37, 0.98}, {0.41, 3.52, 1.03}};
  ASSERT_TRUE(EntropyColumns::Worthwhile(table, cameras));
  const EntropyColumns columns(table, map, cameras);
  EXPECT_LT(columns.num_cells(), 4 * table.num_offsets());
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const Eigen::Vector3d snapped = columns.SnapToLattice(cameras[c]);
    EXPECT_LE((snapped - cameras[c]).cwiseAbs().maxCoeff(), 0.5 * res + 1e-12);
    const PerceptionCache shared = columns.Cache(cameras[c]);
    const PerceptionCache alone = BuildPerceptionCache(table, map, snapped);
    ASSERT_EQ(shared.num_yaw_bins(), 360);
    if (c == 0) {
      EXPECT_EQ(snapped, cameras[0]);
    }
    EXPECT_EQ(shared.bin_values(), alone.bin_values()) << "camera " << c;
    EXPECT_NE(shared.BinValue(0), shared.BinValue(180));  // the map is not uniform
  }
  // The same from the grid's log-odds.
  const mapping::OccupancyGrid grid =
      ScannedGrid(Eigen::Vector3i(140, 140, 40), Eigen::Vector3d(0.3, 1.0, 1.0), 20, &rng);
  const EntropyColumns grid_columns(table, grid, cameras);
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const PerceptionCache alone =
        BuildPerceptionCache(table, grid, grid_columns.SnapToLattice(cameras[c]));
    EXPECT_EQ(grid_columns.Cache(cameras[c]).bin_values(), alone.bin_values()) << "camera " << c;
  }
  // A camera whose table leaves the box.
  EXPECT_THROW(columns.Cache(Eigen::Vector3d(4.0, 0.0, 1.0)), std::invalid_argument);
}

TEST(PerceptionTest, EntropyColumnsAreWorthwhileOnlyForCamerasThatShareCells) {
  const FrustumCellTable table(CameraFrustum{}, 0.1, 360);
  const std::vector<Eigen::Vector3d> one = {{0.0, 0.0, 1.0}};
  const std::vector<Eigen::Vector3d> near = {{0.0, 0.0, 1.0}, {1.2, 0.0, 1.0}, {0.0, 1.5, 1.1}};
  const std::vector<Eigen::Vector3d> apart = {{0.0, 0.0, 1.0}, {100.0, 0.0, 1.0}};
  EXPECT_FALSE(EntropyColumns::Worthwhile(table, one));
  EXPECT_TRUE(EntropyColumns::Worthwhile(table, near));
  EXPECT_FALSE(EntropyColumns::Worthwhile(table, apart));
  const std::vector<Eigen::Vector3d> bad = {{0.0, 0.0, 1.0}, {std::nan(""), 0.0, 1.0}};
  EXPECT_FALSE(EntropyColumns::Worthwhile(table, bad));
  const testing::DenseOccupancy map(Eigen::Vector3d(-9.0, -9.0, 0.0),
                                    Eigen::Vector3d(9.0, 9.0, 3.0), 0.1);
  EXPECT_THROW(EntropyColumns(table, map, bad), std::invalid_argument);
  EXPECT_THROW(EntropyColumns(table, map, std::vector<Eigen::Vector3d>{}), std::invalid_argument);
  // A box too large to hold (a swarm spread over a kilometre), rejected before it is allocated.
  const std::vector<Eigen::Vector3d> spread = {{0.0, 0.0, 1.0}, {1000.0, 1000.0, 1.0}};
  EXPECT_THROW(EntropyColumns(table, map, spread), std::invalid_argument);
}

TEST(PerceptionTest, CacheInterpolatesPeriodically) {
  std::vector<double> values(8);
  for (int g = 0; g < 8; ++g) values[static_cast<std::size_t>(g)] = g;
  const PerceptionCache cache(values);
  const double width = 2.0 * kPi / 8.0;
  const double yaw0 = -kPi + 0.5 * width;  // Bin 0.
  EXPECT_NEAR(cache.Value(yaw0), 0.0, 1e-12);
  EXPECT_NEAR(cache.Value(yaw0 + 0.25 * width), 0.25, 1e-12);
  EXPECT_NEAR(cache.Value(yaw0 + 3.5 * width), 3.5, 1e-12);
  // Between bin 7 and bin 0 across the seam at +-pi.
  EXPECT_NEAR(cache.Value(kPi - 0.25 * width), 7.0 - 0.25 * 7.0, 1e-9);
  EXPECT_NEAR(cache.Value(-kPi + 0.25 * width), 7.0 - 0.75 * 7.0, 1e-9);
  EXPECT_NEAR(cache.Value(yaw0 + 2.0 * kPi), 0.0, 1e-9);
  double d = 0.0;
  cache.Value(yaw0 + 1.5 * width, &d);
  EXPECT_NEAR(d, 1.0 / width, 1e-9);
}

TEST(PerceptionTest, RejectsMismatchedResolution) {
  const FrustumCellTable table(CameraFrustum{}, 0.2, 72);
  const testing::UniformOccupancy map(0.1);
  EXPECT_THROW(BuildPerceptionCache(table, map, Eigen::Vector3d::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
