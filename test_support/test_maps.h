#pragma once

// Occupancy maps for the active-sensing tests and the DPSO benchmark (header-only; the real
// mapping::OccupancyGrid lives in planner/mapping).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "planner/map_interfaces.h"
#include "world_gen/world_description.h"

namespace canopy::planner::active_sensing::testing {

/// Every cell has the same probability (0.5: all unknown).
class UniformOccupancy final : public OccupancyQuery {
 public:
  explicit UniformOccupancy(double resolution, double p = 0.5) : resolution_(resolution), p_(p) {}
  double OccupancyProbability(const Eigen::Vector3d&) const override { return p_; }
  double resolution() const override { return resolution_; }
  bool InMap(const Eigen::Vector3d&) const override { return true; }

 private:
  double resolution_;
  double p_;
};

/// Dense voxel array over an axis-aligned box; 0.5 outside.
class DenseOccupancy final : public OccupancyQuery {
 public:
  DenseOccupancy(const Eigen::Vector3d& min_W, const Eigen::Vector3d& max_W, double resolution)
      : min_W_(min_W), resolution_(resolution), inv_resolution_(1.0 / resolution) {
    for (int a = 0; a < 3; ++a) {
      size_[a] = std::max(1, static_cast<int>(std::ceil((max_W[a] - min_W[a]) / resolution)));
    }
    p_.assign(static_cast<std::size_t>(size_[0]) * size_[1] * size_[2], 0.5f);
  }
  double OccupancyProbability(const Eigen::Vector3d& p_W) const override {
    // Truncation is floor once the negative side is rejected (and avoids a libm floor call).
    const double u = (p_W.x() - min_W_.x()) * inv_resolution_;
    const double v = (p_W.y() - min_W_.y()) * inv_resolution_;
    const double w = (p_W.z() - min_W_.z()) * inv_resolution_;
    if (!(u >= 0.0 && v >= 0.0 && w >= 0.0)) return 0.5;
    const int x = static_cast<int>(u);
    const int y = static_cast<int>(v);
    const int z = static_cast<int>(w);
    if (x >= size_[0] || y >= size_[1] || z >= size_[2]) return 0.5;
    return p_[Index(x, y, z)];
  }
  // The point query's arithmetic, with the stack's column resolved once (the layout is
  // z-contiguous).
  void OccupancyProbabilityLattice(const Eigen::Vector3d& p0, double spacing,
                                   std::span<const LatticeStack> stacks,
                                   double* out) const override {
    for (const LatticeStack& s : stacks) {
      const double u = (p0.x() + s.i * spacing - min_W_.x()) * inv_resolution_;
      const double v = (p0.y() + s.j * spacing - min_W_.y()) * inv_resolution_;
      const int x = static_cast<int>(u);
      const int y = static_cast<int>(v);
      if (!(u >= 0.0 && v >= 0.0) || x >= size_[0] || y >= size_[1]) {
        out = std::fill_n(out, s.l_count, 0.5);
        continue;
      }
      const float* column = p_.data() + Index(x, y, 0);
      for (int l = s.l_begin; l < s.l_begin + s.l_count; ++l) {
        const double w = (p0.z() + l * spacing - min_W_.z()) * inv_resolution_;
        const int z = static_cast<int>(w);
        *out++ = w >= 0.0 && z < size_[2] ? column[z] : 0.5;
      }
    }
  }
  double resolution() const override { return resolution_; }
  bool InMap(const Eigen::Vector3d& p_W) const override {
    for (int a = 0; a < 3; ++a) {
      const double u = (p_W[a] - min_W_[a]) / resolution_;
      if (u < 0.0 || u >= size_[a]) return false;
    }
    return true;
  }
  int size(int axis) const { return size_[axis]; }
  /// Centre of cell (x, y, z), W.
  Eigen::Vector3d CellCentre(int x, int y, int z) const {
    return min_W_ + resolution_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
  }
  void Set(int x, int y, int z, double p) { p_[Index(x, y, z)] = static_cast<float>(p); }

 private:
  std::size_t Index(int x, int y, int z) const {
    return (static_cast<std::size_t>(x) * size_[1] + y) * size_[2] + z;
  }
  Eigen::Vector3d min_W_;
  double resolution_;
  double inv_resolution_;
  int size_[3] = {1, 1, 1};
  std::vector<float> p_;
};

/// A "realistic map" of a forest as a formation sees it mid-flight: cells inside a trunk have
/// p = 0.97 where seen, cells seen free 0.12, the rest unknown (0.5). Seen = x below `seen_x`
/// (the region already flown through and looked at), W.
inline DenseOccupancy ForestMap(const world_gen::WorldDescription& world,
                                const Eigen::Vector3d& min_W, const Eigen::Vector3d& max_W,
                                double resolution, double seen_x) {
  DenseOccupancy map(min_W, max_W, resolution);
  for (int x = 0; x < map.size(0); ++x) {
    for (int y = 0; y < map.size(1); ++y) {
      const Eigen::Vector3d c = map.CellCentre(x, y, 0);
      double tree_top = -1e9;  // Top of the trunk containing this column, or none.
      for (const world_gen::Cylinder& cyl : world.cylinders) {
        if ((c.head<2>() - cyl.center_W).norm() <= cyl.radius) {
          tree_top = world.ground_z + cyl.height;
          break;
        }
      }
      for (int z = 0; z < map.size(2); ++z) {
        const Eigen::Vector3d cz = map.CellCentre(x, y, z);
        if (cz.x() >= seen_x) continue;
        map.Set(x, y, z, cz.z() >= world.ground_z && cz.z() <= tree_top ? 0.97 : 0.12);
      }
    }
  }
  return map;
}

}  // namespace canopy::planner::active_sensing::testing
