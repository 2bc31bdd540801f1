#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "render/image.h"
#include "render/scene_frame.h"
#include "world_gen/world_description.h"

namespace canopy::render {

/// What a 2-D top-down figure of a flight shows (like Figs. 5-6 of Peng et al.). Frame W, m.
struct FlightFigureData {
  std::vector<std::vector<Eigen::Vector3d>> trajectories;  ///< Per UAV executed path (xy used).
  std::vector<int> colour_indices;  ///< Palette index per trajectory; empty = 0, 1, 2, ...
  std::vector<FovTriangle> fovs;    ///< FOV triangles to draw (e.g. at a few instants).
  std::vector<Eigen::Vector3d> uav_positions;  ///< Markers (e.g. formation at those instants).
  std::optional<Eigen::Vector3d> start_W;      ///< Start marker.
  std::optional<Eigen::Vector3d> goal_W;       ///< Goal marker.
};

/// Appearance of the figure.
struct TopDownFigureOptions {
  double pixels_per_metre = 20.0;  ///< Scale, px/m, (0, 500].
  int margin_px = 30;              ///< Blank border around the world's bounds, px, >= 0.
  double grid_spacing = 5.0;       ///< Grid line spacing, m, > 0; labelled on the axes.
  double fov_alpha = 0.25;         ///< Fill opacity of FOV triangles, [0, 1].
  int line_thickness_px = 2;       ///< Trajectory line width, px, >= 1.
  bool highlight_overlap = true;   ///< Fill regions inside >= 2 FOV triangles in yellow.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Pixel (x right, y down; continuous, pixel (i, j) spans [i, i + 1) x [j, j + 1)) of the W point
/// `p_W` (its xy) in the figure of `world`: W x to the right, W y up.
Eigen::Vector2d FigurePixel(const world_gen::WorldDescription& world,
                            const TopDownFigureOptions& options, const Eigen::Vector3d& p_W);

/// Size of the figure of `world` (width, height), px.
Eigen::Vector2i FigureSize(const world_gen::WorldDescription& world,
                           const TopDownFigureOptions& options);

/// Draws the figure with OpenCV only (no GL): white background, grey grid, obstacles as dark
/// filled discs and rotated rectangles, FOV triangles filled translucent with outlines (overlaps
/// highlighted), trajectories as coloured polylines, start and goal markers.
Image DrawTopDownFigure(const world_gen::WorldDescription& world, const FlightFigureData& data,
                        const TopDownFigureOptions& options);

/// Colour of obstacles in the figure, RGB.
inline constexpr unsigned char kFigureObstacleRgb[3] = {70, 70, 70};
/// Background colour of the figure, RGB.
inline constexpr unsigned char kFigureBackgroundRgb[3] = {255, 255, 255};

}  // namespace canopy::render
