#include "planner/mapping/voxel_downsample.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

TEST(VoxelDownsampleTest, CentroidPerVoxel) {
  const std::vector<Eigen::Vector3d> points = {
      {0.01, 0.02, 0.03}, {0.09, 0.08, 0.07},   // voxel (0, 0, 0)
      {0.15, 0.05, 0.05},                       // voxel (1, 0, 0)
      {-0.05, 0.05, 0.05}, {-0.01, 0.01, 0.09}, // voxel (-1, 0, 0)
      {0.05, 0.05, 0.25}};                      // voxel (0, 0, 2)
  const std::vector<Eigen::Vector3d> out = VoxelDownsample(points, 0.1);
  ASSERT_EQ(out.size(), 4u);
  // Ordered by z, y, x.
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3d(-0.03, 0.03, 0.07), 1e-12));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3d(0.05, 0.05, 0.05), 1e-12));
  EXPECT_TRUE(out[2].isApprox(Eigen::Vector3d(0.15, 0.05, 0.05), 1e-12));
  EXPECT_TRUE(out[3].isApprox(Eigen::Vector3d(0.05, 0.05, 0.25), 1e-12));
}

TEST(VoxelDownsampleTest, OneOutputPerOccupiedVoxelWhateverTheInputOrder) {
  Rng rng(7);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5000; ++i) {
    points.emplace_back(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0), rng.Uniform(0.0, 0.5));
  }
  const double voxel = 0.25;
  const std::vector<Eigen::Vector3d> out = VoxelDownsample(points, voxel);
  EXPECT_EQ(out.size(), 8u * 8u * 2u);
  // Every centroid lies in a distinct voxel.
  std::vector<Eigen::Vector3i> keys;
  for (const auto& p : out) keys.push_back((p / voxel).array().floor().cast<int>());
  for (std::size_t i = 1; i < keys.size(); ++i) EXPECT_NE(keys[i], keys[i - 1]);
  // Reversing the input gives the same voxels in the same order (centroids to rounding).
  std::vector<Eigen::Vector3d> reversed(points.rbegin(), points.rend());
  const std::vector<Eigen::Vector3d> out2 = VoxelDownsample(reversed, voxel);
  ASSERT_EQ(out2.size(), out.size());
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_LT((out[i] - out2[i]).norm(), 1e-12);
  // Same input twice: bit-identical.
  EXPECT_EQ(VoxelDownsample(points, voxel), out);
}

// The output is one centroid per voxel in the order of the packed key (z, then y, then x), the
// points of a voxel summed in input order: a reference built with std::map on the voxel index,
// over clouds spanning negative and positive coordinates, a wide one and a narrow one.
TEST(VoxelDownsampleTest, CentroidsInKeyOrderAsAnOrderedMapGivesThem) {
  Rng rng(3);
  for (const double extent : {0.3, 40.0}) {
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 5000; ++i) {
      points.emplace_back(rng.Uniform(-extent, extent), rng.Uniform(-extent, 2.0 * extent),
                          rng.Uniform(-0.5 * extent, extent));
    }
    const double voxel = 0.05;
    const double inv = 1.0 / voxel;  // as VoxelDownsample scales
    std::map<std::tuple<long, long, long>, std::pair<Eigen::Vector3d, int>> cells;
    for (const Eigen::Vector3d& p : points) {
      const auto key = std::make_tuple(static_cast<long>(std::floor(p.z() * inv)),
                                       static_cast<long>(std::floor(p.y() * inv)),
                                       static_cast<long>(std::floor(p.x() * inv)));
      auto& [sum, count] = cells[key];
      if (count == 0) sum.setZero();
      sum += p;
      ++count;
    }
    const std::vector<Eigen::Vector3d> out = VoxelDownsample(points, voxel);
    ASSERT_EQ(out.size(), cells.size());
    std::size_t i = 0;
    for (const auto& [key, cell] : cells) {
      const Eigen::Vector3d expected = cell.first / static_cast<double>(cell.second);
      ASSERT_EQ(out[i], expected) << "extent " << extent << " voxel " << i;  // bit for bit
      ++i;
    }
  }
}

TEST(VoxelDownsampleTest, RejectsBadArguments) {
  const std::vector<Eigen::Vector3d> points = {{0.0, 0.0, 0.0}};
  EXPECT_THROW(VoxelDownsample(points, 0.0), std::invalid_argument);
  EXPECT_THROW(VoxelDownsample(points, -1.0), std::invalid_argument);
  const std::vector<Eigen::Vector3d> bad = {{0.0, std::nan(""), 0.0}};
  EXPECT_THROW(VoxelDownsample(bad, 0.1), std::invalid_argument);
  EXPECT_TRUE(VoxelDownsample(std::vector<Eigen::Vector3d>{}, 0.1).empty());
}

}  // namespace
}  // namespace canopy::planner::mapping
