#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

namespace canopy::planner::mapping {

/// A vertical cylinder fitted to the arc of a trunk that one scan saw, W, m.
struct TrunkCircle {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  ///< Axis in the xy plane.
  double radius = 0.0;
  double z_min = 0.0;         ///< Height of the arc's lowest point.
  double z_max = 0.0;         ///< And of its highest.
  double rms_residual = 0.0;  ///< RMS of (distance to the axis - radius) over the arc's cells.
  double arc_span = 0.0;      ///< Angle the seen arc spans about the axis, rad.
};

/// Settings of FitTrunkCircles.
struct TrunkCircleParams {
  double cell_size = 0.1;   ///< Horizontal cells in which points are linked into arcs, m, > 0.
  double max_radius = 1.0;  ///< Circles larger than this are not trunks, m, > cell_size.
  int min_cells = 5;        ///< Arcs of fewer cells are not fitted (too short to tell), >= 3.
  /// Largest RMS residual of an accepted fit, in cells: a flat wall or a corner fits badly.
  double max_rms_cells = 0.5;
  double min_arc_span = 1.0;  ///< Shortest seen arc about the fitted axis, rad (57 deg).
};

/// The trunks that one scan saw from one side: the points (hits seen from origin_W, W) are
/// linked into arcs by 8-connected horizontal cells of `cell_size` (heights ignored: trunks are
/// vertical), and a circle is fitted to each arc's cell means (Kasa's algebraic fit, FitCircle).
/// An arc is a trunk when the fit is good (max_rms_cells), the axis lies behind the arc as the
/// sensor sees it (farther than the arc's mean), the radius is in (cell_size, max_radius] and
/// the arc spans at least min_arc_span about the axis. Non-finite points are ignored. In the
/// order of each arc's lowest horizontal cell.
std::vector<TrunkCircle> FitTrunkCircles(const Eigen::Vector3d& origin_W,
                                         std::span<const Eigen::Vector3d> points_W,
                                         const TrunkCircleParams& params);

/// Kasa's algebraic circle fit to 2-D points (at least 3, not collinear): minimises
/// sum (|p - c|^2 - r^2)^2. Sets centre, radius and rms_residual; false when the points do not
/// determine a circle.
bool FitCircle(std::span<const Eigen::Vector2d> points, TrunkCircle* circle);

}  // namespace canopy::planner::mapping
