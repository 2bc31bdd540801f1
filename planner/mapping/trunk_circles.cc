#include "planner/mapping/trunk_circles.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

#include "common/check.h"

namespace canopy::planner::mapping {
namespace {

constexpr std::int64_t kKeyOffset = std::int64_t{1} << 30;

std::uint64_t CellKey(std::int64_t ix, std::int64_t iy) {
  return (static_cast<std::uint64_t>(ix + kKeyOffset) << 32) |
         static_cast<std::uint64_t>(iy + kKeyOffset);
}

// Union-find root of i, halving the path.
int Find(std::vector<int>* parent, int i) {
  std::vector<int>& p = *parent;
  while (p[i] != i) {
    p[i] = p[p[i]];
    i = p[i];
  }
  return i;
}

}  // namespace

bool FitCircle(std::span<const Eigen::Vector2d> points, TrunkCircle* circle) {
  CANOPY_REQUIRE(circle != nullptr, "circle is null");
  if (points.size() < 3) return false;
  // About the mean, for conditioning: |q|^2 + D q_x + E q_y + F = 0 in least squares.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d q = p - mean;
    const Eigen::Vector3d row(q.x(), q.y(), 1.0);
    normal += row * row.transpose();
    rhs -= row * q.squaredNorm();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
      ldlt.vectorD().minCoeff() <= 1e-12 * std::max(1.0, ldlt.vectorD().maxCoeff())) {
    return false;
  }
  const Eigen::Vector3d s = ldlt.solve(rhs);
  const Eigen::Vector2d center_q(-0.5 * s.x(), -0.5 * s.y());
  const double r2 = center_q.squaredNorm() - s.z();
  if (!(r2 > 0.0) || !s.allFinite()) return false;
  circle->center_W = mean + center_q;
  circle->radius = std::sqrt(r2);
  double sum2 = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const double e = (p - circle->center_W).norm() - circle->radius;
    sum2 += e * e;
  }
  circle->rms_residual = std::sqrt(sum2 / static_cast<double>(points.size()));
  return true;
}

std::vector<TrunkCircle> FitTrunkCircles(const Eigen::Vector3d& origin_W,
                                         std::span<const Eigen::Vector3d> points_W,
                                         const TrunkCircleParams& params) {
  CANOPY_REQUIRE(params.cell_size > 0.0 && params.max_radius > params.cell_size &&
                     params.min_cells >= 3 && params.max_rms_cells >= 0.0,
                 "bad TrunkCircleParams");
  std::vector<TrunkCircle> circles;
  const double inv = 1.0 / params.cell_size;
  // (horizontal cell key, point index), sorted: the cells in key order, their points together.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(points_W.size());
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    const Eigen::Vector3d& p = points_W[i];
    if (!p.allFinite() || std::abs(p.x() * inv) > 1e9 || std::abs(p.y() * inv) > 1e9) continue;
    keyed.emplace_back(CellKey(static_cast<std::int64_t>(std::floor(p.x() * inv)),
                               static_cast<std::int64_t>(std::floor(p.y() * inv))),
                       static_cast<std::uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  // Cells: key, the mean of their points' (x, y), and their points' height range.
  std::vector<std::uint64_t> cell_keys;
  std::vector<Eigen::Vector2d> cell_mean;
  std::vector<Eigen::Vector2d> cell_z;  // (min, max)
  for (std::size_t k = 0; k < keyed.size();) {
    std::size_t end = k;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    Eigen::Vector2d z(std::numeric_limits<double>::infinity(),
                      -std::numeric_limits<double>::infinity());
    while (end < keyed.size() && keyed[end].first == keyed[k].first) {
      const Eigen::Vector3d& p = points_W[keyed[end].second];
      sum += p.head<2>();
      z = Eigen::Vector2d(std::min(z.x(), p.z()), std::max(z.y(), p.z()));
      ++end;
    }
    cell_keys.push_back(keyed[k].first);
    cell_mean.push_back(sum / static_cast<double>(end - k));
    cell_z.push_back(z);
    k = end;
  }
  const int num_cells = static_cast<int>(cell_keys.size());
  std::vector<int> parent(num_cells);
  for (int i = 0; i < num_cells; ++i) parent[i] = i;
  // Links each cell with its neighbours at +x, +y, +x+y and +x-y (8-connectivity).
  constexpr std::uint64_t kX = std::uint64_t{1} << 32;
  for (int i = 0; i < num_cells; ++i) {
    for (const std::uint64_t neighbour :
         {cell_keys[i] + kX, cell_keys[i] + 1, cell_keys[i] + kX + 1, cell_keys[i] + kX - 1}) {
      const auto it = std::lower_bound(cell_keys.begin(), cell_keys.end(), neighbour);
      if (it == cell_keys.end() || *it != neighbour) continue;
      const int a = Find(&parent, i);
      const int b = Find(&parent, static_cast<int>(it - cell_keys.begin()));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  // Arcs in order of their first cell (a root is its arc's lowest cell).
  std::vector<std::pair<int, int>> by_root(num_cells);  // (root, cell)
  for (int i = 0; i < num_cells; ++i) by_root[i] = {Find(&parent, i), i};
  std::sort(by_root.begin(), by_root.end());
  std::vector<Eigen::Vector2d> arc;
  const Eigen::Vector2d origin_xy = origin_W.head<2>();
  for (std::size_t k = 0; k < by_root.size();) {
    std::size_t end = k;
    while (end < by_root.size() && by_root[end].first == by_root[k].first) ++end;
    const std::size_t count = end - k;
    const std::size_t first = k;
    k = end;
    if (count < static_cast<std::size_t>(params.min_cells)) continue;
    arc.clear();
    Eigen::Vector2d arc_mean = Eigen::Vector2d::Zero();
    TrunkCircle circle;
    circle.z_min = std::numeric_limits<double>::infinity();
    circle.z_max = -std::numeric_limits<double>::infinity();
    for (std::size_t j = first; j < end; ++j) {
      const int cell = by_root[j].second;
      arc.push_back(cell_mean[cell]);
      arc_mean += arc.back();
      circle.z_min = std::min(circle.z_min, cell_z[cell].x());
      circle.z_max = std::max(circle.z_max, cell_z[cell].y());
    }
    arc_mean /= static_cast<double>(count);
    if (!FitCircle(arc, &circle) || !(circle.radius > params.cell_size) ||
        circle.radius > params.max_radius ||
        circle.rms_residual > params.max_rms_cells * params.cell_size ||
        (circle.center_W - origin_xy).norm() <= (arc_mean - origin_xy).norm()) {
      continue;
    }
    // The span about the axis, from the direction to the sensor (the seen arc faces it).
    const Eigen::Vector2d to_sensor = origin_xy - circle.center_W;
    const double base = std::atan2(to_sensor.y(), to_sensor.x());
    double lo = std::numbers::pi, hi = -std::numbers::pi;
    for (const Eigen::Vector2d& m : arc) {
      const Eigen::Vector2d q = m - circle.center_W;
      const double angle = std::remainder(std::atan2(q.y(), q.x()) - base, 2.0 * std::numbers::pi);
      lo = std::min(lo, angle);
      hi = std::max(hi, angle);
    }
    circle.arc_span = hi - lo;
    if (circle.arc_span >= params.min_arc_span) circles.push_back(circle);
  }
  return circles;
}

}  // namespace canopy::planner::mapping
