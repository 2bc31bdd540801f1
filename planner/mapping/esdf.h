#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "planner/map_interfaces.h"
#include "planner/mapping/occupancy_grid.h"

namespace canopy::planner::mapping {

/// ESDF settings.
struct EsdfParams {
  /// Distances are exact up to this value and capped at +-max_distance beyond it, m, > 0.
  /// It bounds an incremental update: only cells within max_distance of a changed cell are
  /// recomputed (from obstacles within 2 max_distance). 2 m is past every clearance the
  /// formation planner asks for (its obstacle cost vanishes beyond ~1 m).
  double max_distance = 2.0;
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// Signed Euclidean distance field over an OccupancyGrid's window, by the exact linear-time
/// distance transform of Felzenszwalb & Huttenlocher (2012), separable along x, y, z.
/// Cell values (m, between cell centres): a free cell holds +distance to the nearest occupied
/// cell, an occupied cell -distance to the nearest free cell; both capped at max_distance.
/// Unknown cells count as free (the grid's occupied test decides). Queries interpolate the
/// cell values trilinearly (cell centres at (g + 0.5) resolution).
class Esdf : public DistanceField {
 public:
  /// Takes the grid's geometry and computes the whole window.
  Esdf(const EsdfParams& params, const OccupancyGrid& grid);

  /// Brings the field up to date with the grid: the whole window after the grid's window moved
  /// (or its geometry differs), else only the cells within max_distance of the region whose
  /// occupancy flipped since the last update (grid->TakeChangedRegion()). Returns the number of
  /// cells written.
  std::int64_t Update(OccupancyGrid* grid);
  /// Recomputes the whole window from the grid.
  void UpdateAll(const OccupancyGrid& grid);

  // DistanceField.
  double Distance(const Eigen::Vector3d& p_W) const override;
  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const override;
  bool InMap(const Eigen::Vector3d& p_W) const override;
  Eigen::Vector3d MapMin() const override;
  Eigen::Vector3d MapMax() const override;

  /// Signed distance of a window cell, m (max_distance outside the window).
  double CellDistance(const Eigen::Vector3i& cell) const;
  /// The cell box written by the last Update (empty when nothing changed).
  const CellBox& last_update_region() const { return last_region_; }
  const EsdfParams& params() const { return params_; }

 private:
  void TakeGeometry(const OccupancyGrid& grid);
  int StorageIndex(const Eigen::Vector3i& cell) const;
  /// Transforms over `compute` (global cells, inside the window) and writes `write` (a subset).
  void Compute(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write);
  /// 1-D lower envelope of parabolas on f (n values, stride), in place.
  void Transform1d(double* f, int n, std::ptrdiff_t stride);

  EsdfParams params_;
  double resolution_ = 0.1;
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i origin_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i base_ = Eigen::Vector3i::Zero();
  std::uint64_t grid_version_ = 0;
  double cap2_ = 0.0;  ///< (max_distance / resolution)^2, cell units.
  std::vector<double> distance_;  ///< Signed, m, in the grid's storage order.
  CellBox last_region_;
  // Scratch, reused between updates.
  std::vector<double> positive_;
  std::vector<double> negative_;
  std::vector<double> row_;
  std::vector<double> out_;
  std::vector<double> z_;
  std::vector<int> v_;
};

}  // namespace canopy::planner::mapping
