#include "planner/mapping/raycast.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <tuple>
#include <vector>

#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

using Key = std::tuple<int, int, int>;
Key KeyOf(const Eigen::Vector3i& c) { return {c.x(), c.y(), c.z()}; }

// Length of the part of segment a -> b inside the unit cell `c` (cell units), slab method.
double OverlapLength(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3i& c) {
  const Eigen::Vector3d d = b - a;
  double t0 = 0.0;
  double t1 = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double lo = c[i];
    const double hi = c[i] + 1.0;
    if (d[i] == 0.0) {
      if (a[i] < lo || a[i] >= hi) return 0.0;
      continue;
    }
    double ta = (lo - a[i]) / d[i];
    double tb = (hi - a[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0 ? (t1 - t0) * d.norm() : 0.0;
}

TEST(RaycastTest, DdaVisitsExactlyTheCellsTheSegmentCrosses) {
  Rng rng(123);
  const double res = 0.1;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-1, 1));
    const Eigen::Vector3d b = a + Eigen::Vector3d(rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5),
                                                  rng.Uniform(-0.8, 0.8));
    std::vector<Eigen::Vector3i> visited;
    TraverseCells(a, b, res, [&](const Eigen::Vector3i& c) { visited.push_back(c); });
    // Consecutive cells are face neighbours; start and end cells are the endpoints' cells.
    ASSERT_FALSE(visited.empty());
    EXPECT_EQ(visited.front(), (a / res).array().floor().cast<int>().matrix());
    EXPECT_EQ(visited.back(), (b / res).array().floor().cast<int>().matrix());
    for (std::size_t i = 1; i < visited.size(); ++i) {
      EXPECT_EQ((visited[i] - visited[i - 1]).cwiseAbs().sum(), 1);
    }
    std::set<Key> dda;
    for (const auto& c : visited) dda.insert(KeyOf(c));
    EXPECT_EQ(dda.size(), visited.size()) << "a cell visited twice";

    // Brute force 1: every cell of the bounding box the segment passes through (positive
    // length) is visited, and nothing else.
    const Eigen::Vector3d as = a / res;
    const Eigen::Vector3d bs = b / res;
    const Eigen::Vector3i lo = as.cwiseMin(bs).array().floor().cast<int>();
    const Eigen::Vector3i hi = as.cwiseMax(bs).array().floor().cast<int>();
    std::set<Key> crossed;
    for (int x = lo.x(); x <= hi.x(); ++x) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int z = lo.z(); z <= hi.z(); ++z) {
          if (OverlapLength(as, bs, Eigen::Vector3i(x, y, z)) > 1e-9) crossed.insert({x, y, z});
        }
      }
    }
    EXPECT_EQ(dda, crossed) << "trial " << trial;

    // Brute force 2: a fine-step march (1e-4 cells) finds no cell outside the DDA's set, and
    // misses only cells the segment clips by less than a few steps.
    std::set<Key> marched;
    const int steps = static_cast<int>((bs - as).norm() / 1e-4) + 1;
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector3d p = as + (bs - as) * (static_cast<double>(s) / steps);
      marched.insert(KeyOf(p.array().floor().cast<int>()));
    }
    for (const Key& k : marched) EXPECT_TRUE(dda.count(k)) << "trial " << trial;
    for (const Key& k : dda) {
      if (!marched.count(k)) {
        const auto [x, y, z] = k;
        EXPECT_LT(OverlapLength(as, bs, Eigen::Vector3i(x, y, z)), 3e-4) << "trial " << trial;
      }
    }
  }
}

TEST(RaycastTest, AxisAlignedAndDegenerateSegments) {
  std::vector<Eigen::Vector3i> v;
  auto collect = [&](const Eigen::Vector3i& c) { v.push_back(c); };
  TraverseCells(Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Vector3d(0.55, 0.05, 0.05), 0.1, collect);
  ASSERT_EQ(v.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(v[i], Eigen::Vector3i(i, 0, 0));
  v.clear();
  TraverseCells(Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Vector3d(0.05, -0.25, 0.05), 0.1, collect);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v.back(), Eigen::Vector3i(0, -3, 0));
  v.clear();
  TraverseCells(Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Vector3d(0.05, 0.05, 0.05), 0.1, collect);
  ASSERT_EQ(v.size(), 1u);
}

}  // namespace
}  // namespace canopy::planner::mapping
