#include "experiments/world_oracle.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"

namespace canopy::experiments {
namespace {

// Cell index range [lo, hi] of the cells [g, g + 1) * resolution that meet [a, b].
std::pair<int, int> CellRange(double a, double b, double resolution) {
  return {static_cast<int>(std::floor(a / resolution)),
          static_cast<int>(std::floor(b / resolution))};
}

// Distance from p to the square cell [g, g + 1) * resolution in xy.
double DistanceToCell(const Eigen::Vector2d& p, int gx, int gy, double resolution) {
  const double lo_x = gx * resolution, lo_y = gy * resolution;
  const double dx = std::max({lo_x - p.x(), 0.0, p.x() - (lo_x + resolution)});
  const double dy = std::max({lo_y - p.y(), 0.0, p.y() - (lo_y + resolution)});
  return std::hypot(dx, dy);
}

}  // namespace

WorldOccupancyOracle::WorldOccupancyOracle(world_gen::WorldDescription world)
    : world_(std::move(world)) {
  world_gen::Validate(world_);
}

std::vector<Eigen::Vector3i> WorldOccupancyOracle::OccupiedCells(const Eigen::Vector3i& min_cell,
                                                                 const Eigen::Vector3i& max_cell,
                                                                 double resolution) const {
  CANOPY_REQUIRE(resolution > 0.0 && std::isfinite(resolution), "resolution = " << resolution);
  std::vector<Eigen::Vector3i> cells;
  auto centre = [&](int g) { return (g + 0.5) * resolution; };
  // The cells of an xy column that meet [z0, z1].
  auto add_column = [&](int gx, int gy, double z0, double z1) {
    auto [lo, hi] = CellRange(z0, z1, resolution);
    lo = std::max(lo, min_cell.z());
    hi = std::min(hi, max_cell.z());
    for (int gz = lo; gz <= hi; ++gz) cells.emplace_back(gx, gy, gz);
  };
  const double ground = world_.ground_z;
  for (int gx = min_cell.x(); gx <= max_cell.x(); ++gx) {
    for (int gy = min_cell.y(); gy <= max_cell.y(); ++gy) {
      add_column(gx, gy, -1e9, std::nextafter(ground, -1e300));  // below the ground plane
    }
  }
  for (const world_gen::Cylinder& c : world_.cylinders) {
    auto [x0, x1] = CellRange(c.center_W.x() - c.radius, c.center_W.x() + c.radius, resolution);
    auto [y0, y1] = CellRange(c.center_W.y() - c.radius, c.center_W.y() + c.radius, resolution);
    for (int gx = std::max(x0, min_cell.x()); gx <= std::min(x1, max_cell.x()); ++gx) {
      for (int gy = std::max(y0, min_cell.y()); gy <= std::min(y1, max_cell.y()); ++gy) {
        if (DistanceToCell(c.center_W, gx, gy, resolution) < c.radius) {
          add_column(gx, gy, ground, std::nextafter(ground + c.height, -1e300));
        }
      }
    }
  }
  for (const world_gen::Box& b : world_.boxes) {
    const double reach = b.half_extents.head<2>().norm();
    auto [x0, x1] = CellRange(b.center_W.x() - reach, b.center_W.x() + reach, resolution);
    auto [y0, y1] = CellRange(b.center_W.y() - reach, b.center_W.y() + reach, resolution);
    const double cy = std::cos(b.yaw), sy = std::sin(b.yaw);
    for (int gx = std::max(x0, min_cell.x()); gx <= std::min(x1, max_cell.x()); ++gx) {
      for (int gy = std::max(y0, min_cell.y()); gy <= std::min(y1, max_cell.y()); ++gy) {
        // The cell centre in the box's own axes; the box grown by the cell's half diagonal
        // (boxes are rare in the forests: a slight over-approximation at their corners).
        const double dx = centre(gx) - b.center_W.x(), dy = centre(gy) - b.center_W.y();
        const double u = cy * dx + sy * dy, v = -sy * dx + cy * dy;
        const double grow = resolution * std::sqrt(0.5);
        if (std::abs(u) < b.half_extents.x() + grow && std::abs(v) < b.half_extents.y() + grow) {
          add_column(gx, gy, b.center_W.z() - b.half_extents.z(),
                     b.center_W.z() + b.half_extents.z());
        }
      }
    }
  }
  return cells;
}

}  // namespace canopy::experiments
