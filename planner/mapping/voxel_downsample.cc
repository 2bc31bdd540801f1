#include "planner/mapping/voxel_downsample.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "common/check.h"

namespace canopy::planner::mapping {
namespace {

constexpr std::int64_t kKeyBits = 21;
constexpr std::int64_t kKeyOffset = std::int64_t{1} << (kKeyBits - 1);

}  // namespace

std::vector<Eigen::Vector3d> VoxelDownsample(std::span<const Eigen::Vector3d> points,
                                             double voxel_size) {
  CANOPY_REQUIRE(std::isfinite(voxel_size) && voxel_size > 0.0,
                 "voxel_size must be finite and > 0, got " << voxel_size);
  const double inv = 1.0 / voxel_size;
  // (packed voxel key, point index); the key orders z, y, x.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    CANOPY_REQUIRE(p.allFinite(), "point " << i << " is not finite");
    std::uint64_t key = 0;
    for (int axis = 2; axis >= 0; --axis) {
      const double cell = std::floor(p[axis] * inv);
      CANOPY_REQUIRE(std::abs(cell) < static_cast<double>(kKeyOffset),
                     "point " << i << " lies too far from the origin (" << p.transpose() << ")");
      key = (key << kKeyBits) |
            static_cast<std::uint64_t>(static_cast<std::int64_t>(cell) + kKeyOffset);
    }
    keyed[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3d> out;
  std::size_t begin = 0;
  while (begin < keyed.size()) {
    std::size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) {
      sum += points[keyed[end].second];
      ++end;
    }
    out.push_back(sum / static_cast<double>(end - begin));
    begin = end;
  }
  return out;
}

}  // namespace canopy::planner::mapping
