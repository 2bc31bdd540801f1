#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/huge_pages.h"
#include "planner/map_interfaces.h"
#include "planner/mapping/occupancy_grid.h"

namespace canopy::planner::mapping {

/// ESDF settings.
struct EsdfParams {
  /// Distances are exact up to this value and capped at +-max_distance beyond it, m, > 0.
  /// It bounds an incremental update: only cells within max_distance of a changed cell are
  /// recomputed (from obstacles within 2 max_distance). 2 m is well above the obstacle
  /// clearance a trajectory optimiser asks of it (ego-planner-swarm's dist0 is 0.5 m) and keeps
  /// the region of one frame's update small (BM_EsdfUpdate, docs/benchmarks.md).
  double max_distance = 2.0;
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// Signed Euclidean distance field over an OccupancyGrid's window, by an exact distance
/// transform separable along x, y, z: Felzenszwalb & Huttenlocher's (2012) linear-time lower
/// envelope, or, for the positive field's y and z passes under a cap of at most
/// kMaxWindowedRadius cells, the minimum over the offsets below the cap (MinPlusRows: O(cap)
/// per cell, but 16 cells at a time and stopping early, which beats the envelope at the
/// flights' cap of 20 cells). Both give the same integers.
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
  /// UpdateAll; `none_occupied`: the grid is known to hold no occupied cell (the constructor
  /// checked), so every cell is written as the cap without the passes.
  void UpdateWhole(const OccupancyGrid& grid, bool none_occupied);
  /// The distance of a cell with no occupied cell within the cap, m.
  double CappedDistance() const;
  /// Storage coordinate on `axis` of the window coordinate `w` (cell - origin, in [0, size)).
  int StorageCoordinate(int axis, int w) const {
    const int s = w + base_[axis];
    return s >= size_[axis] ? s - size_[axis] : s;
  }
  int StorageIndex(const Eigen::Vector3i& cell) const {
    int s[3];
    for (int i = 0; i < 3; ++i) s[i] = StorageCoordinate(i, cell[i] - origin_[i]);
    return s[0] + size_[0] * (s[1] + size_[1] * s[2]);
  }
  /// Transforms over `compute` (global cells, inside the window) and writes `write` (a subset).
  void Compute(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write);
  /// The shape of one Compute, in cells of its compute box.
  struct ComputeShape {
    Eigen::Vector3i m = Eigen::Vector3i::Zero();   ///< Size of the compute box.
    std::ptrdiff_t sy = 0;                         ///< y stride of the fields.
    std::ptrdiff_t sz = 0;                         ///< z stride of the fields.
    Eigen::Vector3i w0 = Eigen::Vector3i::Zero();  ///< First written cell.
    Eigen::Vector3i w1 = Eigen::Vector3i::Zero();  ///< Last written cell.
    int width = 0;                                 ///< Written cells per row.
    std::int16_t cap2_16 = 0;  ///< ceil(cap2_): the windowed passes' cap (when Windowed()).
  };
  /// Compute's first step: its shape, with the fields and the scratch sized for it.
  ComputeShape PrepareCompute(const CellBox& compute, const CellBox& write);
  /// Compute's x and y passes, plane by plane.
  void XyPasses(const OccupancyGrid& grid, const CellBox& compute, const ComputeShape& shape);
  /// Compute's z pass over the slab of constant y (0-based in the compute box).
  void ZPassOfSlab(const ComputeShape& shape, int y);
  /// Compute's last step on that slab: the signed distances of its written cells, m.
  void WriteSlab(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write,
                 const ComputeShape& shape, int y);
  /// The positive field's y and z passes are MinPlusRows' (int16) at this cap.
  bool Windowed() const {
    return cap2_ <= static_cast<double>(kMaxWindowedRadius) * kMaxWindowedRadius;
  }
  /// Walks the `width` cells of a window row from global cell `first` along +x a contiguous
  /// piece of storage at a time (the row wraps at most once): f(x, index, piece) for the cells
  /// x .. x + piece - 1 of the row, at storage indices index .. index + piece - 1.
  template <class F>
  void ForEachRowPiece(const Eigen::Vector3i& first, int width, F&& f) const;
  /// The x pass over plane z (0-based in `compute`) into the positive field (positive16 when
  /// Windowed(), else positive) and negative, read straight from the grid; marks the columns
  /// holding occupied cells in column_y_ and column_z_ and the rows holding one in
  /// row_present_x_.
  void DistanceRows(const OccupancyGrid& grid, const CellBox& compute, int z);
  /// Transform1d of a negative-field column, run of occupied cells by run.
  void TransformNegative(std::int32_t* f, int n, std::ptrdiff_t stride);
  /// Transform1d over a span of at most kShortSpan cells, by brute force.
  void MinPlusShort(std::int32_t* f, int n, std::ptrdiff_t stride) const;
  static constexpr int kShortSpan = 16;
  /// 1-D lower envelope of parabolas on f (n values, stride), in place.
  void Transform1d(std::int32_t* f, int n, std::ptrdiff_t stride);

  /// A squared distance at or beyond the cap (no parabola). Small enough that adding a squared
  /// offset below the cap cannot overflow (MinPlusRows).
  static constexpr std::int32_t kAbsent = 1 << 30;
  /// Up to this cap in cells the positive field's y and z passes are the windowed minimum
  /// (MinPlusRows), on int16 values, above it the lower envelope (Transform1d) on int32 ones,
  /// whose cost does not grow with the cap.
  static constexpr int kMaxWindowedRadius = 40;
  /// kAbsent of the int16 fields: a squared distance below the cap (< 40^2) added to it stays
  /// below 2^15.
  static constexpr std::int16_t kAbsent16 = 1 << 14;

  EsdfParams params_;
  double resolution_ = 0.1;
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i origin_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i base_ = Eigen::Vector3i::Zero();
  std::uint64_t grid_version_ = 0;
  double cap2_ = 0.0;  ///< (max_distance / resolution)^2, cell units.
  canopy::HugeVector<double> distance_;  ///< Signed, m, in the grid's storage order.
  std::vector<double> distance_of_;  ///< min(sqrt(v) resolution, max_distance), v < cap2_
  CellBox last_region_;
  /// The fields of one Compute: squared cell distances (exact integers below the cap, so 32
  /// bits suffice and halve the memory traffic of doubles) or kAbsent. They hold nothing from
  /// one Compute to the next, so every Esdf of a thread shares one set (the ScratchFields()):
  /// the maps of a simulator's UAVs touch one set of fresh memory instead of one each, and its
  /// pages are warm for the next map.
  struct Fields {
    canopy::HugeVector<std::int32_t> positive;
    canopy::HugeVector<std::int32_t> negative;
    /// The windowed path's positive field after the x pass and after the y pass (int16: half
    /// the memory traffic, twice the lanes).
    canopy::HugeVector<std::int16_t> positive16;
    canopy::HugeVector<std::int16_t> positive16_y;
  };
  static Fields& ScratchFields();
  // Scratch, reused between updates.
  std::vector<std::int16_t> slab16_;  ///< One slab after the z pass.
  /// Per (z, y): the row of the x pass holds a value below the cap; the same after the y pass.
  std::vector<std::uint8_t> row_present_x_;
  std::vector<std::uint8_t> row_present_y_;
  /// Per z, of the slab's z pass: its input row holds a value below the cap; its output row
  /// does (a row without one is written as the cap without reading the grid).
  std::vector<std::uint8_t> slab_in_present_;
  std::vector<std::uint8_t> slab_out_present_;
  std::vector<std::uint8_t> occupied_;
  /// Per (z, x) of the compute box: the y column holds an occupied cell; per (y, x): the z one.
  std::vector<std::uint8_t> column_y_;
  std::vector<std::uint8_t> column_z_;
  std::vector<double> row_;
  std::vector<double> z_;
  std::vector<int> v_;
};

}  // namespace canopy::planner::mapping
