#pragma once

#include <Eigen/Core>

namespace canopy::planner {

/// Read-only signed distance field over a bounded region of W. Implemented by
/// mapping::Esdf; tests may implement it analytically. Distances in m, frame W.
class DistanceField {
 public:
  virtual ~DistanceField() = default;
  /// Signed distance to the nearest occupied space (negative inside), trilinearly interpolated.
  /// Points outside the map region are clamped to the region's boundary.
  virtual double Distance(const Eigen::Vector3d& p_W) const = 0;
  /// As Distance, with the analytic gradient of the interpolant (d distance / d p_W).
  virtual double DistanceAndGradient(const Eigen::Vector3d& p_W,
                                     Eigen::Vector3d* gradient_W) const = 0;
  /// True when p_W lies inside the region the field covers.
  virtual bool InMap(const Eigen::Vector3d& p_W) const = 0;
  /// Axis-aligned region covered, W.
  virtual Eigen::Vector3d MapMin() const = 0;
  virtual Eigen::Vector3d MapMax() const = 0;
};

/// Read-only occupancy probabilities (unknown space = 0.5). Implemented by
/// mapping::OccupancyGrid.
class OccupancyQuery {
 public:
  virtual ~OccupancyQuery() = default;
  /// Occupancy probability of the cell containing p_W, in [0, 1]; 0.5 when unknown or outside.
  virtual double OccupancyProbability(const Eigen::Vector3d& p_W) const = 0;
  /// OccupancyProbability at the vertical stack of points (x, y, z0 + l dz), l = l_begin ..
  /// l_begin + count - 1 (z computed exactly so), into out[0 .. count). The same values as the
  /// point query; a map overrides it to read a stack without a virtual call and a window test per
  /// cell (the perception cache reads about 340,000 cells per camera position this way).
  virtual void OccupancyProbabilityStack(double x, double y, double z0, double dz, int l_begin,
                                         int count, double* out) const {
    for (int k = 0; k < count; ++k) {
      out[k] = OccupancyProbability(Eigen::Vector3d(x, y, z0 + (l_begin + k) * dz));
    }
  }
  /// Cell edge length, m.
  virtual double resolution() const = 0;
  virtual bool InMap(const Eigen::Vector3d& p_W) const = 0;
};

}  // namespace canopy::planner
