#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "planner/map_interfaces.h"

namespace canopy::planner::active_sensing {

/// The depth camera's view frustum: a pyramid with its apex at the camera, looking level along
/// the UAV's yaw (camera optical axis = body x, no pitch), horizontal field of view
/// `horizontal_fov`, vertical field of view from the image aspect ratio, cut at `max_depth`
/// along the optical axis. Defaults from the paper, Sec. VI (60 deg, 5 m).
struct CameraFrustum {
  double horizontal_fov = std::numbers::pi / 3.0;  ///< Horizontal field of view, rad, (0, pi).
  double aspect_ratio = 4.0 / 3.0;  ///< Image width / height, > 0 (640 x 480 by default).
  double max_depth = 5.0;           ///< Depth cut along the optical axis, m, > 0.
  /// Vertical field of view, rad: 2 atan(tan(horizontal_fov / 2) / aspect_ratio).
  double VerticalFov() const;
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// InFrustum's terms that do not depend on dz: 0 < f <= max_depth and |l| <= f tan_half_h
/// (see InFrustum); writes the forward distance f to *forward either way.
inline bool InFrustumHorizontally(double dx, double dy, double cos_yaw, double sin_yaw,
                                  double max_depth, double tan_half_h, double* forward) {
  const double f = dx * cos_yaw + dy * sin_yaw;
  *forward = f;
  if (!(f > 0.0) || f > max_depth) return false;
  const double l = -dx * sin_yaw + dy * cos_yaw;
  return (l < 0.0 ? -l : l) <= f * tan_half_h;
}

/// True when the offset (dx, dy, dz) (m, W axes, from the camera) lies inside the frustum of a
/// camera with yaw whose cosine and sine are `cos_yaw`, `sin_yaw`: forward f = dx c + dy s,
/// lateral l = -dx s + dy c; inside iff 0 < f <= max_depth, |l| <= f tan(hfov/2) and
/// |dz| <= f tan(vfov/2). `tan_half_h`, `tan_half_v` are those tangents.
inline bool InFrustum(double dx, double dy, double dz, double cos_yaw, double sin_yaw,
                      double max_depth, double tan_half_h, double tan_half_v) {
  double f = 0.0;
  return InFrustumHorizontally(dx, dy, cos_yaw, sin_yaw, max_depth, tan_half_h, &f) &&
         (dz < 0.0 ? -dz : dz) <= f * tan_half_v;
}

/// Entropy of one occupancy cell, nats: H(p) = -p ln p - (1 - p) ln(1 - p), the paper's
/// -sum p log p taken over the cell's two states (occupied, free); ln 2 for an unknown cell
/// (p = 0.5), 0 for p = 0 or 1. `p` is clamped to [0, 1].
double CellEntropy(double p);

/// Which map cells count as "inside the frustum". The map is sampled on the lattice
/// p_C + resolution (i, j, l), i, j, l integers, p_C the camera position: a lattice with the
/// map's spacing hits each map cell at most once, whatever the map's origin, and a sample counts
/// when its offset resolution (i, j, l) lies inside the frustum (InFrustum). The table lists, for
/// every lattice offset that is inside at some yaw, the yaw bins where it is inside: yaw bin g has
/// yaw -pi + (g + 1/2) 2 pi / G (half-bin offset, so that no bin yaw lies exactly on a frustum
/// face through a lattice axis or diagonal). It depends only on the camera and the resolution,
/// so one table serves every UAV, time and planning cycle.
class FrustumCellTable {
 public:
  /// Builds the table by testing InFrustum at every bin yaw within fov/2 of each offset's bearing.
  /// Throws std::invalid_argument on a bad camera, resolution (> 0 m) or num_yaw_bins (>= 8).
  FrustumCellTable(const CameraFrustum& camera, double resolution, int num_yaw_bins = 360);

  /// A vertical stack of lattice offsets (i, j, l_begin .. l_begin + l_count - 1) that are inside
  /// at the same yaw bins: the runs of bins [begin, end).
  struct Cell {
    std::int16_t i = 0, j = 0;   ///< Horizontal offset in lattice steps (x, y).
    std::int16_t l_begin = 0;    ///< Lowest vertical offset in lattice steps.
    std::uint16_t l_count = 1;   ///< Number of stacked offsets, >= 1.
    std::uint16_t num_runs = 0;  ///< 1 to kMaxRuns.
    std::uint16_t begin[3] = {0, 0, 0};
    std::uint16_t end[3] = {0, 0, 0};
  };
  static constexpr int kMaxRuns = 3;

  const CameraFrustum& camera() const { return camera_; }
  double resolution() const { return resolution_; }
  int num_yaw_bins() const { return num_yaw_bins_; }
  /// Yaw of bin g, rad: -pi + (g + 0.5) 2 pi / num_yaw_bins.
  double BinYaw(int g) const;
  /// Yaw spacing of the bins, rad.
  double bin_width() const { return bin_width_; }
  /// The stacks of offsets, columns in (i, j) order, l ascending.
  const std::vector<Cell>& cells() const { return cells_; }
  /// The same stacks as lattice reads (for OccupancyQuery::OccupancyProbabilityLattice).
  const std::vector<LatticeStack>& stacks() const { return stacks_; }
  /// The corners of the box that holds every stack's offsets (i, j, l), lattice steps.
  const Eigen::Vector3i& lattice_min() const { return lattice_min_; }
  const Eigen::Vector3i& lattice_max() const { return lattice_max_; }
  /// Number of lattice offsets inside at some yaw (sum of l_count): map reads per cache.
  std::int64_t num_offsets() const { return num_offsets_; }
  /// Number of lattice cells inside the frustum at bin g (the same for every camera position).
  int CellsInFrustum(int g) const { return cells_per_bin_[static_cast<std::size_t>(g)]; }
  /// Mean over bins of CellsInFrustum: the normaliser of the perception term.
  double MeanCellsInFrustum() const { return mean_cells_per_bin_; }

 private:
  CameraFrustum camera_;
  double resolution_;
  int num_yaw_bins_;
  double bin_width_;
  std::vector<Cell> cells_;
  std::vector<LatticeStack> stacks_;
  Eigen::Vector3i lattice_min_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i lattice_max_ = Eigen::Vector3i::Zero();
  std::vector<int> cells_per_bin_;
  double mean_cells_per_bin_ = 0.0;
  std::int64_t num_offsets_ = 0;
};

/// A UAV's perception value (Sec. IV, Peng et al.: PerceptionValue(theta) = entropy of the cells
/// in its frustum) at one camera position, tabulated on the FrustumCellTable's yaw bins. At a bin
/// yaw the value equals DirectPerceptionValue there (up to the fixed point's rounding, at most
/// 5e-13 nats a cell); in between it is interpolated linearly, periodically in yaw. This is what
/// repeats across particles: all 40 x 20 particle evaluations of one UAV at one t_k share one
/// camera position, so the map is read once per t_k instead of once per particle.
class PerceptionCache {
 public:
  PerceptionCache() = default;
  explicit PerceptionCache(std::vector<double> bin_values);
  /// Perception value at `yaw` (rad, any value, wrapped), nats; with its derivative d/dyaw
  /// (of the interpolant, nats/rad) when `derivative` is non-null.
  double Value(double yaw, double* derivative = nullptr) const;
  /// Value at bin g exactly.
  double BinValue(int g) const { return values_[static_cast<std::size_t>(g)]; }
  int num_yaw_bins() const { return static_cast<int>(values_.size()); }
  const std::vector<double>& bin_values() const { return values_; }

 private:
  std::vector<double> values_;
  double inv_bin_width_ = 0.0;
};

/// Builds a UAV's perception cache at camera position `p_C_W` (m, W) by reading every cell the
/// table lists once and adding its entropy to the yaw bins where it is inside (difference array,
/// then a prefix sum; entropies summed in fixed point, 2^-40 nats). Throws std::invalid_argument
/// when the map's resolution differs from the table's (relative 1e-9) or p_C_W is not finite.
PerceptionCache BuildPerceptionCache(const FrustumCellTable& table, const OccupancyQuery& map,
                                     const Eigen::Vector3d& p_C_W);

/// The map's cell entropies on one lattice, summed up every vertical column, for the perception
/// caches of many camera positions at once (a swarm's UAVs at the times of one yaw plan): each
/// map cell is read once instead of once per camera whose frustum can reach it, and each stack
/// of the table costs two reads of the column sums instead of one read per offset.
///
/// The lattice is p_ref + resolution (a, b, c), p_ref the first camera position, over the box
/// that holds every given camera's table. A camera's cache is taken at its position snapped to
/// that lattice (SnapToLattice: at most half a cell away on each axis); there it equals
/// BuildPerceptionCache's up to the rounding of the lattice's coordinates (both sum the cells'
/// entropies in the same fixed point, so at p_ref they are equal to the bit).
class EntropyColumns {
 public:
  /// Reads the box around `p_C_W` (at least one position, finite) from `map`. Throws
  /// std::invalid_argument on an empty or non-finite `p_C_W`, a map resolution that differs from
  /// the table's, or positions more than 30000 lattice steps apart or whose box holds more
  /// than 2^25 cells. `table` must outlive the object.
  EntropyColumns(const FrustumCellTable& table, const OccupancyQuery& map,
                 std::span<const Eigen::Vector3d> p_C_W);

  /// The position on the lattice nearest `p_C_W`.
  Eigen::Vector3d SnapToLattice(const Eigen::Vector3d& p_C_W) const;
  /// The perception cache at SnapToLattice(p_C_W). Throws std::invalid_argument when that
  /// position's table does not lie inside the box (p_C_W not near one of the constructor's).
  PerceptionCache Cache(const Eigen::Vector3d& p_C_W) const;
  /// Cells read (the box's volume in cells).
  std::int64_t num_cells() const {
    return static_cast<std::int64_t>(size_.x()) * size_.y() * size_.z();
  }

  /// The box's volume in cells for these positions (0 when empty, -1 when they cannot share one).
  static std::int64_t BoxCells(const FrustumCellTable& table,
                               std::span<const Eigen::Vector3d> p_C_W);
  /// True when sharing pays: two positions or more whose box can be read (see the
  /// constructor) and holds fewer cells than their separate caches read (BoxCells < positions x
  /// table.num_offsets()).
  static bool Worthwhile(const FrustumCellTable& table, std::span<const Eigen::Vector3d> p_C_W);

 private:
  static Eigen::Vector3i Offset(const Eigen::Vector3d& p_ref, double resolution,
                                const Eigen::Vector3d& p_C_W);
  static bool Box(const FrustumCellTable& table, const Eigen::Vector3d& p_ref,
                  std::span<const Eigen::Vector3d> p_C_W, Eigen::Vector3i* lo, Eigen::Vector3i* hi);

  const FrustumCellTable* table_;
  Eigen::Vector3d p_ref_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i lo_ = Eigen::Vector3i::Zero();    ///< Box corner, lattice steps from p_ref.
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();  ///< Box size, lattice steps.
  /// Per column (a, b) in a-major order, the sums of the entropies (2^-40 nats) of levels below
  /// c, c = 0 .. size_.z().
  std::vector<std::uint64_t> prefix_;
};

/// The direct computation, the reference for the cache: enumerates the lattice around p_C_W,
/// keeps the offsets inside the frustum at `yaw` and sums their CellEntropy, nats.
/// `num_cells` (optional) gets the number of cells inside.
double DirectPerceptionValue(const OccupancyQuery& map, const CameraFrustum& camera,
                             const Eigen::Vector3d& p_C_W, double yaw, int* num_cells = nullptr);

}  // namespace canopy::planner::active_sensing
