#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "common/huge_pages.h"
#include "planner/map_interfaces.h"
#include "planner/mapping/trunk_circles.h"

namespace canopy::planner::mapping {

/// Occupancy grid settings. Probabilities are PAPER.md's (ego-planner-swarm grid_map).
/// Window default 20 x 20 x 4 m (200 x 200 x 40 cells, 1.6 M cells, 8 MB): it holds a
/// 4-UAV formation (about 3 m across) plus the 5 m camera range on every side.
struct OccupancyGridParams {
  double resolution = 0.1;          ///< Cell edge, m, > 0.
  Eigen::Vector3i size_cells = Eigen::Vector3i(200, 200, 40);  ///< Window size, cells, each >= 2.
  double p_hit = 0.65;              ///< Inverse sensor model at the ray end, in (0.5, 1).
  double p_miss = 0.35;             ///< Inverse sensor model along the ray, in (0, 0.5).
  double p_min = 0.12;              ///< Lower clamp of the cell probability, in (0, 0.5).
  double p_max = 0.97;              ///< Upper clamp, in (0.5, 1).
  double p_occupied = 0.80;         ///< A cell is occupied when its probability exceeds this,
                                    ///< in [0.5, p_max).
  /// Rays longer than this are cut here and only clear space (no hit), m, > 0. Camera range
  /// (5 m) plus room for the spread of points resampled from a GMM.
  double max_range = 6.0;
  /// A hit also counts for the never-observed cells up to this far behind it along the ray
  /// (obstacles are assumed at least this thick), so the unseen side of a trunk is not free
  /// space to the planner; observed cells are never changed this way and these inferred cells
  /// stay unknown. 0 disables, m, in [0, 2]; trunks are 0.25-1.05 m thick.
  double hit_thickness = 0.5;
  /// The inside of each trunk that a scan of measured points saw from one side (an arc of hits
  /// fitted by a vertical circle of radius up to this, FitTrunkCircles) counts as a hit for its
  /// never-observed cells over the arc's heights: a trunk thicker than hit_thickness is
  /// otherwise open at the back, where no camera has looked. Not for points resampled from a
  /// mixture (ScanPoints). 0 disables, m, 0 or in (resolution, 5].
  double trunk_fill_max_radius = 1.0;
  /// Cells of a hit ray closer than this to its end point get no miss: a ray that grazes a
  /// surface, or ends on a point resampled from a Gaussian a little behind it, does not carve
  /// the surface away. 0 disables, m, in [0, 1].
  double miss_skip_distance = 0.2;
  /// Rays are walked from their end back towards the sensor and stop at the first cell that an
  /// earlier ray of the same scan already cleared, as ego-planner's raycastProcess does: the
  /// rays of a scan converge on the sensor, so the cells beyond are nearly all cleared already
  /// (a cell crossed only by the part of a ray past that point keeps its state). false: every
  /// ray is walked whole.
  bool stop_at_cleared = false;
  bool operator==(const OccupancyGridParams&) const = default;
  void Validate() const;            ///< Throws std::invalid_argument naming the bad field.
};

/// What the points of a scan are.
enum class ScanPoints {
  kMeasured,  ///< Where rays ended on a surface (a depth frame, a raw cloud message).
  /// Drawn from a mixture fitted to such points (a GMM message): they spread about the surface
  /// by each component's extent, so the arcs they make are not the surface's (no trunk fill).
  kResampled,
};

/// Axis-aligned box of global cell indices, both corners included.
struct CellBox {
  Eigen::Vector3i min = Eigen::Vector3i::Zero();
  Eigen::Vector3i max = Eigen::Vector3i::Constant(-1);
  bool empty() const { return (max.array() < min.array()).any(); }
  void Extend(const Eigen::Vector3i& cell);
};

/// What one scan does to a grid, before any cell is updated: the cells its rays mark and how,
/// by storage index in the window at `window_origin`. It depends on the grid's params and window
/// origin only, not on what the cells hold, so a grid with the same params and window origin gets
/// exactly InsertRays' result from ApplyScan (a simulator whose UAVs receive the same message
/// walks it once).
struct ScanMarks {
  Eigen::Vector3i window_origin = Eigen::Vector3i::Zero();
  std::vector<int> cells;  ///< Storage indices, each once.
  /// Per cell: 1 miss, 2 hit, 3 inferred hit (hit_thickness, trunk_fill_max_radius; applies to
  /// unknown cells only),
  /// 4 miss within miss_skip_distance of a hit (applies to unknown cells only).
  std::vector<std::uint8_t> flags;
};

/// Log-odds occupancy grid in a ring buffer that moves with a given centre (Usenko et al. 2017).
/// Global cell index g = floor(p_W / resolution); the window covers g in
/// [window_origin, window_origin + size_cells). Cells outside the window are unknown (p 0.5).
class OccupancyGrid : public OccupancyQuery {
 public:
  /// Window centred on center_W. Throws std::invalid_argument on bad params.
  explicit OccupancyGrid(const OccupancyGridParams& params,
                         const Eigen::Vector3d& center_W = Eigen::Vector3d::Zero());

  /// Moves the window so that it is centred on center_W (to the cell). Cells that stay inside
  /// keep their state; cells that leave are reset to unknown. Bumps window_version() when the
  /// window moved.
  void Recenter(const Eigen::Vector3d& center_W);

  /// Inserts one scan: for each point a ray from origin_W, by 3-D DDA. Cells along the ray get
  /// a miss, the cell containing the point a hit; each cell is updated at most once per call
  /// (a hit wins over a miss); with stop_at_cleared a ray ends at a cell already cleared. Rays are
  /// clipped to the window; a ray longer than max_range is cut there and only misses; a point
  /// outside the window gives no hit. Non-finite points are skipped. W, m.
  /// `free_ends_W`: rays of the same scan that saw nothing up to their end (a depth pixel
  /// without a return, cut at the camera's range): their cells get a miss and nothing else.
  /// `kind`: what the points are (the trunk fill applies to measured points only).
  void InsertRays(const Eigen::Vector3d& origin_W, std::span<const Eigen::Vector3d> points_W,
                  std::span<const Eigen::Vector3d> free_ends_W = {},
                  ScanPoints kind = ScanPoints::kMeasured);
  /// The marks InsertRays(origin_W, points_W, {}, kind) would apply, without applying them.
  ScanMarks MarkRays(const Eigen::Vector3d& origin_W, std::span<const Eigen::Vector3d> points_W,
                     ScanPoints kind = ScanPoints::kMeasured);
  /// Applies marks made by a grid with the same params (the caller's to ensure) and returns
  /// true, or returns false and changes nothing when marks.window_origin is not this window's.
  bool ApplyScan(const ScanMarks& marks);
  /// Makes every cell of the window known: `occupied` (global indices; those outside the
  /// window are ignored) at the highest log-odds, all others at the lowest. As a new window,
  /// the next ESDF update recomputes it all. For maps built from the truth (OccupancyOracle).
  void AssignWindow(std::span<const Eigen::Vector3i> occupied);

  // OccupancyQuery.
  double OccupancyProbability(const Eigen::Vector3d& p_W) const override;
  void OccupancyProbabilityLattice(const Eigen::Vector3d& p0, double spacing,
                                   std::span<const LatticeStack> stacks,
                                   double* out) const override;
  bool OccupancyLogOddsLattice(const Eigen::Vector3d& p0, double spacing,
                               std::span<const LatticeStack> stacks, float* out) const override;
  double resolution() const override { return params_.resolution; }
  bool InMap(const Eigen::Vector3d& p_W) const override;

  /// Log-odds of the cell containing p_W (0 when unknown or outside).
  double LogOdds(const Eigen::Vector3d& p_W) const;
  bool IsOccupied(const Eigen::Vector3d& p_W) const;
  bool IsKnown(const Eigen::Vector3d& p_W) const;
  /// Distance from p_W to the nearest occupied cell centre of the window, capped at `cap`
  /// (returned when none is closer), m. Looks at the cells within cap only.
  double OccupiedDistance(const Eigen::Vector3d& p_W, double cap) const;

  /// Global cell index of a point, and the centre of a cell, W.
  Eigen::Vector3i CellIndex(const Eigen::Vector3d& p_W) const;
  Eigen::Vector3d CellCenter(const Eigen::Vector3i& cell) const;
  bool InWindow(const Eigen::Vector3i& cell) const;
  /// Position of a window cell in the storage arrays (requires InWindow(cell)).
  int StorageIndex(const Eigen::Vector3i& cell) const;
  /// Offset in the storage arrays of the plane through global cell index `g` on `axis` (its
  /// storage coordinate times the axis' stride), -1 outside the window; a window cell's
  /// storage index is the sum of its three offsets.
  int StorageOffset(int axis, int g) const;
  bool CellOccupied(const Eigen::Vector3i& cell) const;
  bool CellKnown(const Eigen::Vector3i& cell) const;
  double CellLogOdds(const Eigen::Vector3i& cell) const;
  /// Occupied test by storage index, for the ESDF.
  bool OccupiedAt(int storage_index) const { return log_odds_[storage_index] > occupied_log_odds_; }

  /// Global indices of all occupied cells of the window, ordered by z, y, x.
  std::vector<Eigen::Vector3i> OccupiedCells() const;

  const Eigen::Vector3i& window_origin() const { return origin_; }
  const Eigen::Vector3i& size_cells() const { return params_.size_cells; }
  /// Window bounds, W, m.
  Eigen::Vector3d WindowMin() const;
  Eigen::Vector3d WindowMax() const;
  /// Incremented whenever Recenter moves the window.
  std::uint64_t window_version() const { return window_version_; }

  /// Cells whose occupied/free state flipped since the last TakeChangedRegion (bounding box).
  const CellBox& changed_region() const { return changed_; }
  /// Returns changed_region() and clears it (called by the ESDF update).
  CellBox TakeChangedRegion();

  /// Raw storage (log-odds, and 1 = known), for comparisons and dumps.
  std::span<const float> log_odds_storage() const { return log_odds_; }
  std::span<const std::uint8_t> known_storage() const { return known_; }
  const OccupancyGridParams& params() const { return params_; }
  double hit_log_odds() const { return hit_log_odds_; }
  double miss_log_odds() const { return miss_log_odds_; }
  double min_log_odds() const { return min_log_odds_; }
  double max_log_odds() const { return max_log_odds_; }
  double occupied_log_odds() const { return occupied_log_odds_; }
  /// OccupiedAt(i) is log_odds_storage()[i] > occupied_threshold().
  float occupied_threshold() const { return occupied_log_odds_; }

 private:
  /// Marks the scan's cells in update_flag_ and touched_.
  /// `hits`: the points end their rays in a hit (false: the rays only clear); `fit_trunks`: and
  /// the trunks they show are filled (trunk_fill_max_radius).
  template <bool kStopAtCleared>
  void MarkScan(const Eigen::Vector3d& origin_W, std::span<const Eigen::Vector3d> points_W,
                bool hits, bool fit_trunks);
  void MarkScan(const Eigen::Vector3d& origin_W, std::span<const Eigen::Vector3d> points_W,
                std::span<const Eigen::Vector3d> free_ends_W, ScanPoints kind);
  /// Marks the never-observed cells up to hit_thickness behind a hit that ended in end_cell at
  /// `end`, along the ray's unit `direction` (flag 3).
  void MarkBehindHit(const Eigen::Vector3d& end, const Eigen::Vector3d& direction,
                     const Eigen::Vector3i& end_cell);
  /// Marks the cells whose centres lie inside `circle` over its heights (flag 3 where the scan
  /// has not marked them otherwise).
  void MarkTrunkInside(const TrunkCircle& circle);
  /// Updates cells[i] by the flag flag_of(i, cells[i]) returns.
  template <class FlagOf>
  void UpdateCells(std::span<const int> cells, FlagOf&& flag_of);
  template <bool kAllInside, class Visit>
  void WalkStorage(const Eigen::Vector3d& start, const Eigen::Vector3d& end, Visit&& visit) const;
  Eigen::Vector3i StorageToCell(int storage_index) const;
  void ClearStorageSlice(int axis, int slice);

  OccupancyGridParams params_;
  float hit_log_odds_;
  float miss_log_odds_;
  float min_log_odds_;
  float max_log_odds_;
  float occupied_log_odds_;
  Eigen::Vector3i origin_;
  Eigen::Vector3i base_;  ///< Storage coordinate of window_origin (origin mod size).
  canopy::HugeVector<float> log_odds_;
  canopy::HugeVector<std::uint8_t> known_;
  canopy::HugeVector<std::uint8_t>
      update_flag_;  ///< Per-scan scratch: 0 none, else ScanMarks' flags.
  std::vector<int> touched_;
  std::vector<Eigen::Vector3d> hit_points_;  ///< Per-scan scratch: the scan's hits, for the fill.
  CellBox changed_;
  std::uint64_t window_version_ = 0;
};

}  // namespace canopy::planner::mapping
