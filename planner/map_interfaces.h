#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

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

/// A vertical stack of lattice points (i, j, l_begin .. l_begin + l_count - 1), in lattice steps.
struct LatticeStack {
  std::int16_t i = 0;
  std::int16_t j = 0;
  std::int16_t l_begin = 0;
  std::uint16_t l_count = 0;
};

/// The occupancy probability of log-odds l: 1 / (1 + exp(-l)) (0.5 at l = 0, unknown space).
inline double ProbabilityOfLogOdds(double l) { return 1.0 / (1.0 + std::exp(-l)); }

/// Read-only occupancy probabilities (unknown space = 0.5). Implemented by
/// mapping::OccupancyGrid.
class OccupancyQuery {
 public:
  virtual ~OccupancyQuery() = default;
  /// Occupancy probability of the cell containing p_W, in [0, 1]; 0.5 when unknown or outside.
  virtual double OccupancyProbability(const Eigen::Vector3d& p_W) const = 0;
  /// OccupancyProbability on the lattice p0 + spacing (i, j, l): for each stack of `stacks` in
  /// order, the values at l = l_begin .. l_begin + l_count - 1, written consecutively into `out`
  /// (sum of l_count values). Point coordinates are computed exactly as p0.x() + i spacing,
  /// p0.y() + j spacing, p0.z() + l spacing, so the values equal the point query's. A map
  /// overrides it to resolve the lattice's planes once instead of per cell (the perception cache
  /// reads about 340,000 cells per camera position this way).
  virtual void OccupancyProbabilityLattice(const Eigen::Vector3d& p0, double spacing,
                                           std::span<const LatticeStack> stacks,
                                           double* out) const {
    for (const LatticeStack& s : stacks) {
      const double x = p0.x() + s.i * spacing;
      const double y = p0.y() + s.j * spacing;
      for (int l = s.l_begin; l < s.l_begin + s.l_count; ++l) {
        *out++ = OccupancyProbability(Eigen::Vector3d(x, y, p0.z() + l * spacing));
      }
    }
  }
  /// The same lattice as log-odds, for a map that holds log-odds l with OccupancyProbability
  /// = ProbabilityOfLogOdds(l) exactly (0 for unknown space and outside): writes them (float)
  /// and returns true. The default returns false and writes nothing: read
  /// OccupancyProbabilityLattice instead.
  virtual bool OccupancyLogOddsLattice(const Eigen::Vector3d& /*p0*/, double /*spacing*/,
                                       std::span<const LatticeStack> /*stacks*/,
                                       float* /*out*/) const {
    return false;
  }
  /// Cell edge length, m.
  virtual double resolution() const = 0;
  virtual bool InMap(const Eigen::Vector3d& p_W) const = 0;
};

/// The true occupancy of the world, for diagnostic runs that plan on perfect maps (the
/// simulator's mapping.oracle mode; no real UAV has one).
class OccupancyOracle {
 public:
  virtual ~OccupancyOracle() = default;
  /// The cells g (global indices, cell = [g, g + 1) * resolution) in the box
  /// [min_cell, max_cell] that meet an obstacle or the ground.
  virtual std::vector<Eigen::Vector3i> OccupiedCells(const Eigen::Vector3i& min_cell,
                                                     const Eigen::Vector3i& max_cell,
                                                     double resolution) const = 0;
};

}  // namespace canopy::planner
