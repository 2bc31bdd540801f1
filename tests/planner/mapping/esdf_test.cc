#include "planner/mapping/esdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <ostream>
#include <vector>

#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

OccupancyGridParams GridParams(const Eigen::Vector3i& size) {
  OccupancyGridParams p;
  p.size_cells = size;
  return p;
}

void Occupy(OccupancyGrid* grid, const Eigen::Vector3i& cell) {
  const std::vector<Eigen::Vector3d> p = {grid->CellCenter(cell)};
  for (int k = 0; k < 3; ++k) grid->InsertRays(p[0], p);
}

// Random blobs and single cells.
void FillRandom(OccupancyGrid* grid, double fraction, Rng* rng) {
  const Eigen::Vector3i n = grid->size_cells();
  const int count = static_cast<int>(fraction * n.prod());
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) c[a] = static_cast<int>(rng->UniformIndex(n[a]));
    Occupy(grid, grid->window_origin() + c);
  }
}

// Signed distance by brute force over all cells, in cells, capped.
double BruteForce(const OccupancyGrid& grid, const Eigen::Vector3i& cell, double cap_cells) {
  const bool occ = grid.CellOccupied(cell);
  const Eigen::Vector3i n = grid.size_cells();
  double best = std::numeric_limits<double>::infinity();
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i o = grid.window_origin() + Eigen::Vector3i(x, y, z);
        if (grid.CellOccupied(o) != occ) {
          best = std::min(best, static_cast<double>((o - cell).squaredNorm()));
        }
      }
    }
  }
  const double d = std::min(std::sqrt(best), cap_cells);
  return occ ? -d : d;
}

void ExpectEqualsBruteForce(const OccupancyGrid& grid, const Esdf& esdf, double cap_cells) {
  const Eigen::Vector3i n = grid.size_cells();
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i c = grid.window_origin() + Eigen::Vector3i(x, y, z);
        ASSERT_NEAR(esdf.CellDistance(c) / grid.resolution(), BruteForce(grid, c, cap_cells), 1e-9)
            << c.transpose();
      }
    }
  }
}

struct EdtCase {
  Eigen::Vector3i size;
  double fraction;
  double max_distance;
  std::uint64_t seed;
};

// Named in test output by its fields (gtest would otherwise print its bytes, padding included,
// which valgrind reports as uninitialised reads).
void PrintTo(const EdtCase& c, std::ostream* os) {
  *os << c.size.transpose() << " cells, fraction " << c.fraction << ", cap " << c.max_distance
      << " m, seed " << c.seed;
}

class EsdfBruteForceTest : public ::testing::TestWithParam<EdtCase> {};

TEST_P(EsdfBruteForceTest, EqualsBruteForceSignedTransform) {
  const EdtCase& tc = GetParam();
  OccupancyGrid grid(GridParams(tc.size), Eigen::Vector3d(0.33, -0.71, 0.2));
  Rng rng(tc.seed);
  FillRandom(&grid, tc.fraction, &rng);
  EsdfParams params;
  params.max_distance = tc.max_distance;
  const Esdf esdf(params, grid);
  ExpectEqualsBruteForce(grid, esdf, tc.max_distance / grid.resolution());
}

INSTANTIATE_TEST_SUITE_P(
    RandomGrids, EsdfBruteForceTest,
    ::testing::Values(EdtCase{{24, 20, 12}, 0.01, 100.0, 1}, EdtCase{{24, 20, 12}, 0.2, 100.0, 2},
                      EdtCase{{17, 23, 9}, 0.5, 100.0, 3}, EdtCase{{30, 16, 10}, 0.002, 100.0, 4},
                      EdtCase{{24, 20, 12}, 0.03, 0.45, 5}, EdtCase{{20, 20, 20}, 0.6, 0.3, 6},
                      // Caps of the windowed passes (<= 40 cells): rows narrower than a chunk
                      // of 16 columns, a last chunk overlapping the one before, the flights' cap
                      // (20 cells) with far cells, and the largest windowed cap (40 cells).
                      EdtCase{{9, 13, 11}, 0.02, 0.55, 7}, EdtCase{{37, 21, 14}, 0.004, 2.0, 8},
                      EdtCase{{42, 40, 6}, 0.001, 4.0, 9}, EdtCase{{40, 42, 6}, 0.001, 4.01, 10}));

TEST(EsdfTest, EmptyGridIsCappedFreeSpace) {
  OccupancyGrid grid(GridParams({10, 10, 10}));
  EsdfParams params;
  params.max_distance = 0.7;
  const Esdf esdf(params, grid);
  EXPECT_EQ(esdf.Distance(Eigen::Vector3d(0.0, 0.1, 0.2)), 0.7);
}

// A new map's field is written without the passes; it equals what they write (windowed caps and
// the lower envelope's, one not a whole number of cells).
TEST(EsdfTest, AnEmptyGridsFieldIsWhatTheFullComputeWrites) {
  for (const double cap : {0.7, 0.66, 4.5}) {
    OccupancyGrid grid(GridParams({12, 9, 7}));
    EsdfParams params;
    params.max_distance = cap;
    Esdf updated(params, grid);
    grid.Recenter(Eigen::Vector3d(0.35, 0.2, -0.1));
    ASSERT_EQ(updated.Update(&grid), grid.size_cells().prod());  // the passes, over it all
    const Esdf fresh(params, grid);
    const Eigen::Vector3i n = grid.size_cells();
    for (int z = 0; z < n.z(); ++z)
      for (int y = 0; y < n.y(); ++y)
        for (int x = 0; x < n.x(); ++x) {
          const Eigen::Vector3i c = grid.window_origin() + Eigen::Vector3i(x, y, z);
          ASSERT_EQ(fresh.CellDistance(c), updated.CellDistance(c)) << cap;
        }
    EXPECT_EQ(fresh.last_update_region().min, updated.last_update_region().min);
    EXPECT_EQ(fresh.last_update_region().max, updated.last_update_region().max);
  }
}

TEST(EsdfTest, IncrementalUpdateEqualsFullRecompute) {
  OccupancyGridParams gp = GridParams({60, 50, 20});
  OccupancyGrid grid(gp);
  Rng rng(17);
  FillRandom(&grid, 0.004, &rng);
  EsdfParams params;
  params.max_distance = 0.6;
  Esdf esdf(params, grid);
  grid.TakeChangedRegion();
  for (int round = 0; round < 6; ++round) {
    // Local change: occupy a few cells in a small box, and clear some with misses.
    const Eigen::Vector3i corner = grid.window_origin() +
                                   Eigen::Vector3i(static_cast<int>(rng.UniformIndex(50)),
                                                   static_cast<int>(rng.UniformIndex(40)),
                                                   static_cast<int>(rng.UniformIndex(15)));
    for (int i = 0; i < 8; ++i) {
      Occupy(&grid, corner + Eigen::Vector3i(static_cast<int>(rng.UniformIndex(6)),
                                             static_cast<int>(rng.UniformIndex(6)),
                                             static_cast<int>(rng.UniformIndex(4))));
    }
    std::vector<Eigen::Vector3d> far_points;
    for (int i = 0; i < 30; ++i) {
      far_points.push_back(grid.CellCenter(corner) +
                           Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-0.5, 0.5)));
    }
    for (int k = 0; k < 6; ++k) grid.InsertRays(grid.CellCenter(corner), far_points);
    const std::int64_t written = esdf.Update(&grid);
    EXPECT_LT(written, gp.size_cells.prod());
    const Esdf full(params, grid);
    const Eigen::Vector3i n = grid.size_cells();
    for (int z = 0; z < n.z(); ++z)
      for (int y = 0; y < n.y(); ++y)
        for (int x = 0; x < n.x(); ++x) {
          const Eigen::Vector3i c = grid.window_origin() + Eigen::Vector3i(x, y, z);
          ASSERT_EQ(esdf.CellDistance(c), full.CellDistance(c)) << "round " << round;
        }
  }
  // After a move the whole window is recomputed.
  grid.Recenter(Eigen::Vector3d(0.75, -0.3, 0.1));
  EXPECT_EQ(esdf.Update(&grid), gp.size_cells.prod());
  const Esdf fresh(params, grid);
  const Eigen::Vector3i n = grid.size_cells();
  for (int i = 0; i < 300; ++i) {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) c[a] = static_cast<int>(rng.UniformIndex(n[a]));
    c += grid.window_origin();
    ASSERT_NEAR(esdf.CellDistance(c) / grid.resolution(),
                BruteForce(grid, c, params.max_distance / grid.resolution()), 1e-9);
    ASSERT_EQ(esdf.CellDistance(c), fresh.CellDistance(c));
  }
  EXPECT_EQ(esdf.MapMin(), grid.WindowMin());
}

TEST(EsdfTest, InterpolatedGradientMatchesCentralDifferences) {
  OccupancyGrid grid(GridParams({30, 30, 16}));
  Rng rng(5);
  FillRandom(&grid, 0.01, &rng);
  const Esdf esdf(EsdfParams{}, grid);
  const double res = grid.resolution();
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d p;
    bool near_kink = false;
    for (int a = 0; a < 3; ++a) {
      p[a] = rng.Uniform(esdf.MapMin()[a] + res, esdf.MapMax()[a] - res);
      // The interpolant is smooth inside a cell-centre cube; skip points near its faces.
      const double frac = p[a] / res - 0.5 - std::floor(p[a] / res - 0.5);
      near_kink = near_kink || frac < 0.01 || frac > 0.99;
    }
    if (near_kink) continue;
    Eigen::Vector3d grad;
    const double d = esdf.DistanceAndGradient(p, &grad);
    EXPECT_EQ(d, esdf.Distance(p));
    const double h = 1e-7;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      const double fd = (esdf.Distance(p + e) - esdf.Distance(p - e)) / (2 * h);
      ASSERT_NEAR(grad[a], fd, 1e-5) << p.transpose();
    }
    ++checked;
  }
  EXPECT_GT(checked, 1500);
}

// After the window moved, its storage wraps round inside every axis: an interpolated query reads
// the eight cells round it wherever they are stored, so it equals the trilinear interpolation of
// their CellDistance values.
TEST(EsdfTest, InterpolationReadsTheRingBufferAcrossItsWrap) {
  OccupancyGrid grid(GridParams({24, 20, 12}));
  grid.Recenter(Eigen::Vector3d(0.95, -0.75, 0.35));  // moves the window by (9, -8, 3) cells
  Rng rng(9);
  FillRandom(&grid, 0.02, &rng);
  const Esdf esdf(EsdfParams{}, grid);
  const double res = grid.resolution();
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) {
      p[a] = rng.Uniform(esdf.MapMin()[a] + 0.5 * res, esdf.MapMax()[a] - 0.5 * res);
    }
    // The cell-centre cube holding p: its lower corner cell and p's place in it.
    const Eigen::Vector3d u = p / res - Eigen::Vector3d::Constant(0.5);
    const Eigen::Vector3i lo = u.array().floor().cast<int>();
    const Eigen::Vector3d t = u - lo.cast<double>();
    double expected = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3i d(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
      double w = 1.0;
      for (int a = 0; a < 3; ++a) w *= d[a] != 0 ? t[a] : 1.0 - t[a];
      expected += w * esdf.CellDistance(lo + d);
    }
    ASSERT_NEAR(esdf.Distance(p), expected, 1e-12) << p.transpose();
  }
}

TEST(EsdfTest, InterpolatesCellValuesAndClampsOutside) {
  OccupancyGrid grid(GridParams({20, 20, 10}));
  Occupy(&grid, Eigen::Vector3i(0, 0, 0));
  const Esdf esdf(EsdfParams{}, grid);
  // At a cell centre the value is the cell's.
  EXPECT_NEAR(esdf.Distance(grid.CellCenter(Eigen::Vector3i(3, 4, 0))), 0.5, 1e-12);
  EXPECT_NEAR(esdf.Distance(grid.CellCenter(Eigen::Vector3i(0, 0, 0))), -0.1, 1e-12);
  // Halfway between an occupied cell and its free neighbour: 0.
  EXPECT_NEAR(esdf.Distance(Eigen::Vector3d(0.1, 0.05, 0.05)), 0.0, 1e-12);
  // Outside the map: clamped to the boundary, zero gradient across it.
  const Eigen::Vector3d inside = grid.CellCenter(Eigen::Vector3i(9, 2, 3));
  Eigen::Vector3d grad;
  const double outside = esdf.DistanceAndGradient(inside + Eigen::Vector3d(5.0, 0.0, 0.0), &grad);
  EXPECT_NEAR(outside, esdf.Distance(inside), 1e-12);
  EXPECT_EQ(grad.x(), 0.0);
  EXPECT_FALSE(esdf.InMap(inside + Eigen::Vector3d(5.0, 0.0, 0.0)));
  EXPECT_TRUE(esdf.InMap(inside));
  EsdfParams bad;
  bad.max_distance = -1.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::mapping
