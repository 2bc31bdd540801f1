#pragma once

// Test and benchmark helpers: DistanceField implementations from a world_gen::WorldDescription,
// standing in for the mapping ESDF (header-only, not part of the planner library).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "planner/map_interfaces.h"
#include "world_gen/world_description.h"

namespace canopy::planner::formation::testing {

/// Exact signed distance to the world's cylinders (treated as infinitely tall: flight stays
/// below the trunks' tops), inside a box window emulating a local map. Only cylinders within
/// `cull_distance` of the window are considered. Points outside the window are clamped into it.
class WorldDistanceField : public DistanceField {
 public:
  WorldDistanceField(const world_gen::WorldDescription& world, const Eigen::Vector3d& map_min,
                     const Eigen::Vector3d& map_max, double cull_distance = 6.0)
      : min_(map_min), max_(map_max) {
    for (const world_gen::Cylinder& c : world.cylinders) {
      const Eigen::Vector2d q = c.center_W.cwiseMax(min_.head<2>()).cwiseMin(max_.head<2>());
      if ((q - c.center_W).norm() - c.radius <= cull_distance) cylinders_.push_back(c);
    }
  }
  /// Window of half-size `half_xy` in xy around `center`, z in [z_min, z_max].
  static WorldDistanceField Around(const world_gen::WorldDescription& world,
                                   const Eigen::Vector3d& center, double half_xy,
                                   double z_min = 0.0, double z_max = 3.0) {
    return WorldDistanceField(world,
                              Eigen::Vector3d(center.x() - half_xy, center.y() - half_xy, z_min),
                              Eigen::Vector3d(center.x() + half_xy, center.y() + half_xy, z_max));
  }

  double Distance(const Eigen::Vector3d& p_W) const override {
    Eigen::Vector3d g;
    return DistanceAndGradient(p_W, &g);
  }
  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const override {
    const Eigen::Vector3d p = p_W.cwiseMax(min_).cwiseMin(max_);
    double best = kFar;
    gradient_W->setZero();
    for (const world_gen::Cylinder& c : cylinders_) {
      const Eigen::Vector2d d = p.head<2>() - c.center_W;
      const double r = d.norm();
      const double dist = r - c.radius;
      if (dist < best) {
        best = dist;
        if (r > 1e-12) {
          gradient_W->head<2>() = d / r;
        } else {
          gradient_W->head<2>() = Eigen::Vector2d(1.0, 0.0);
        }
        gradient_W->z() = 0.0;
      }
    }
    // Exact gradient of the clamped field: zero along the axes where p_W was clamped.
    for (int a = 0; a < 3; ++a) {
      if (p[a] != p_W[a]) (*gradient_W)[a] = 0.0;
    }
    return best;
  }
  bool InMap(const Eigen::Vector3d& p_W) const override {
    return (p_W.array() >= min_.array()).all() && (p_W.array() <= max_.array()).all();
  }
  Eigen::Vector3d MapMin() const override { return min_; }
  Eigen::Vector3d MapMax() const override { return max_; }
  int num_cylinders() const { return static_cast<int>(cylinders_.size()); }

  /// Value reported far from every obstacle, m.
  static constexpr double kFar = 10.0;

 private:
  Eigen::Vector3d min_;
  Eigen::Vector3d max_;
  std::vector<world_gen::Cylinder> cylinders_;
};

/// A voxel grid sampled from another DistanceField at `resolution`, queried by trilinear
/// interpolation with the interpolant's analytic gradient, as an ESDF is.
class GridDistanceField : public DistanceField {
 public:
  GridDistanceField(const DistanceField& source, double resolution)
      : min_(source.MapMin()), max_(source.MapMax()), res_(resolution) {
    size_ = ((max_ - min_) / res_).array().floor().cast<int>() + 1;
    values_.resize(static_cast<size_t>(size_.prod()));
    for (int z = 0; z < size_.z(); ++z) {
      for (int y = 0; y < size_.y(); ++y) {
        for (int x = 0; x < size_.x(); ++x) {
          values_[Index(x, y, z)] =
              static_cast<float>(source.Distance(min_ + res_ * Eigen::Vector3d(x, y, z)));
        }
      }
    }
  }
  double Distance(const Eigen::Vector3d& p_W) const override {
    Eigen::Vector3d g;
    return DistanceAndGradient(p_W, &g);
  }
  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const override {
    const Eigen::Vector3d s = ((p_W.cwiseMax(min_).cwiseMin(max_)) - min_) / res_;
    Eigen::Vector3i i0;
    Eigen::Vector3d f;
    for (int a = 0; a < 3; ++a) {
      i0[a] = std::clamp(static_cast<int>(std::floor(s[a])), 0, std::max(0, size_[a] - 2));
      f[a] = std::clamp(s[a] - i0[a], 0.0, 1.0);
    }
    double c[2][2][2];
    for (int dz = 0; dz < 2; ++dz) {
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const int x = std::min(i0.x() + dx, size_.x() - 1);
          const int y = std::min(i0.y() + dy, size_.y() - 1);
          const int z = std::min(i0.z() + dz, size_.z() - 1);
          c[dz][dy][dx] = values_[Index(x, y, z)];
        }
      }
    }
    const double c00 = c[0][0][0] * (1 - f.x()) + c[0][0][1] * f.x();
    const double c01 = c[0][1][0] * (1 - f.x()) + c[0][1][1] * f.x();
    const double c10 = c[1][0][0] * (1 - f.x()) + c[1][0][1] * f.x();
    const double c11 = c[1][1][0] * (1 - f.x()) + c[1][1][1] * f.x();
    const double c0 = c00 * (1 - f.y()) + c01 * f.y();
    const double c1 = c10 * (1 - f.y()) + c11 * f.y();
    const double v = c0 * (1 - f.z()) + c1 * f.z();
    const double dx0 = (c[0][0][1] - c[0][0][0]) * (1 - f.y()) + (c[0][1][1] - c[0][1][0]) * f.y();
    const double dx1 = (c[1][0][1] - c[1][0][0]) * (1 - f.y()) + (c[1][1][1] - c[1][1][0]) * f.y();
    gradient_W->x() = (dx0 * (1 - f.z()) + dx1 * f.z()) / res_;
    gradient_W->y() = ((c01 - c00) * (1 - f.z()) + (c11 - c10) * f.z()) / res_;
    gradient_W->z() = (c1 - c0) / res_;
    const Eigen::Vector3d p = p_W.cwiseMax(min_).cwiseMin(max_);
    for (int a = 0; a < 3; ++a) {
      if (p[a] != p_W[a]) (*gradient_W)[a] = 0.0;
    }
    return v;
  }
  bool InMap(const Eigen::Vector3d& p_W) const override {
    return (p_W.array() >= min_.array()).all() && (p_W.array() <= max_.array()).all();
  }
  Eigen::Vector3d MapMin() const override { return min_; }
  Eigen::Vector3d MapMax() const override { return max_; }

 private:
  size_t Index(int x, int y, int z) const {
    return (static_cast<size_t>(z) * size_.y() + y) * size_.x() + x;
  }
  Eigen::Vector3d min_;
  Eigen::Vector3d max_;
  double res_;
  Eigen::Vector3i size_;
  std::vector<float> values_;
};

}  // namespace canopy::planner::formation::testing
