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

using Keyed = std::pair<std::uint64_t, std::uint32_t>;

// Sorts (key, index) pairs that arrive in index order, as std::sort would order them: a stable
// LSD radix sort on the key, 11 bits a pass, skipping the passes whose digit every key shares
// (a frame spans a few metres, so most of the 63 key bits are the same in all its keys).
void SortByKey(std::vector<Keyed>* keyed) {
  constexpr int kDigitBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;
  std::vector<Keyed>& a = *keyed;
  const std::size_t n = a.size();
  if (n < 2) return;
  thread_local std::vector<Keyed> b;  // reused: a frame's keys are too many for the stack
  b.resize(n);
  std::vector<std::size_t> count(kBuckets);
  for (int shift = 0; shift < 3 * kKeyBits; shift += kDigitBits) {
    std::fill(count.begin(), count.end(), 0);
    for (const Keyed& k : a) ++count[(k.first >> shift) & (kBuckets - 1)];
    if (count[(a.front().first >> shift) & (kBuckets - 1)] == n) continue;  // one digit for all
    std::size_t sum = 0;
    for (std::size_t& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (const Keyed& k : a) b[count[(k.first >> shift) & (kBuckets - 1)]++] = k;
    a.swap(b);
  }
}

}  // namespace

std::vector<Eigen::Vector3d> VoxelDownsample(std::span<const Eigen::Vector3d> points,
                                             double voxel_size) {
  CANOPY_REQUIRE(std::isfinite(voxel_size) && voxel_size > 0.0,
                 "voxel_size must be finite and > 0, got " << voxel_size);
  const double inv = 1.0 / voxel_size;
  // (packed voxel key, point index); the key orders z, y, x.
  thread_local std::vector<Keyed> keyed;  // reused between calls, as SortByKey's buffer
  keyed.resize(points.size());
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
  SortByKey(&keyed);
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
