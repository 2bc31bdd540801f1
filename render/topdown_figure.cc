#include "render/topdown_figure.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "common/check.h"
#include "render/image_cv.h"

namespace canopy::render {

void TopDownFigureOptions::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("TopDownFigureOptions::Validate: " + field + " = " +
                                std::to_string(value) + " is out of range");
  };
  if (!(pixels_per_metre > 0.0 && pixels_per_metre <= 500.0)) {
    fail("pixels_per_metre", pixels_per_metre);
  }
  if (margin_px < 0) fail("margin_px", margin_px);
  if (!(grid_spacing > 0.0)) fail("grid_spacing", grid_spacing);
  if (!(fov_alpha >= 0.0 && fov_alpha <= 1.0)) fail("fov_alpha", fov_alpha);
  if (line_thickness_px < 1) fail("line_thickness_px", line_thickness_px);
}

Eigen::Vector2i FigureSize(const world_gen::WorldDescription& world,
                           const TopDownFigureOptions& options) {
  options.Validate();
  const Eigen::Vector2d extent = world.bounds_max - world.bounds_min;
  CANOPY_REQUIRE(extent.x() > 0.0 && extent.y() > 0.0, "world bounds are empty");
  const Eigen::Vector2i size(
      static_cast<int>(std::ceil(extent.x() * options.pixels_per_metre)) + 2 * options.margin_px,
      static_cast<int>(std::ceil(extent.y() * options.pixels_per_metre)) + 2 * options.margin_px);
  CANOPY_REQUIRE(size.x() <= 16384 && size.y() <= 16384,
                 "figure of " << size.x() << " x " << size.y() << " px is too large");
  return size;
}

Eigen::Vector2d FigurePixel(const world_gen::WorldDescription& world,
                            const TopDownFigureOptions& options, const Eigen::Vector3d& p_W) {
  const double s = options.pixels_per_metre;
  return Eigen::Vector2d(options.margin_px + (p_W.x() - world.bounds_min.x()) * s,
                         options.margin_px + (world.bounds_max.y() - p_W.y()) * s);
}

namespace {

// Fixed-point shift for sub-pixel drawing with OpenCV.
constexpr int kShift = 4;
constexpr double kOne = 1 << kShift;

cv::Point ToPoint(const Eigen::Vector2d& pixel) {
  // OpenCV draws integer coordinates at pixel centres; ours put centres at +0.5.
  return cv::Point(static_cast<int>(std::lround((pixel.x() - 0.5) * kOne)),
                   static_cast<int>(std::lround((pixel.y() - 0.5) * kOne)));
}

cv::Scalar Rgb(const Eigen::Vector3d& c) { return cv::Scalar(255 * c.x(), 255 * c.y(), 255 * c.z()); }

}  // namespace

Image DrawTopDownFigure(const world_gen::WorldDescription& world, const FlightFigureData& data,
                        const TopDownFigureOptions& options) {
  options.Validate();
  const Eigen::Vector2i size = FigureSize(world, options);
  // Drawn directly in RGB order.
  cv::Mat mat(size.y(), size.x(), CV_8UC3,
              cv::Scalar(kFigureBackgroundRgb[0], kFigureBackgroundRgb[1], kFigureBackgroundRgb[2]));
  auto pixel = [&](const Eigen::Vector3d& p) { return FigurePixel(world, options, p); };
  auto pixel2 = [&](double x, double y) { return pixel(Eigen::Vector3d(x, y, 0.0)); };

  // Grid and axis labels.
  const double g = options.grid_spacing;
  const cv::Scalar grid(225, 225, 225);
  const cv::Scalar label(120, 120, 120);
  for (double x = std::ceil(world.bounds_min.x() / g) * g; x <= world.bounds_max.x(); x += g) {
    cv::line(mat, ToPoint(pixel2(x, world.bounds_min.y())), ToPoint(pixel2(x, world.bounds_max.y())),
             grid, 1, cv::LINE_AA, kShift);
    char text[32];
    std::snprintf(text, sizeof(text), "%g", x);
    const Eigen::Vector2d p = pixel2(x, world.bounds_min.y());
    cv::putText(mat, text, cv::Point(static_cast<int>(p.x()) - 8, static_cast<int>(p.y()) + 18),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, label, 1, cv::LINE_AA);
  }
  for (double y = std::ceil(world.bounds_min.y() / g) * g; y <= world.bounds_max.y(); y += g) {
    cv::line(mat, ToPoint(pixel2(world.bounds_min.x(), y)), ToPoint(pixel2(world.bounds_max.x(), y)),
             grid, 1, cv::LINE_AA, kShift);
    char text[32];
    std::snprintf(text, sizeof(text), "%g", y);
    const Eigen::Vector2d p = pixel2(world.bounds_min.x(), y);
    cv::putText(mat, text, cv::Point(static_cast<int>(p.x()) - 28, static_cast<int>(p.y()) + 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, label, 1, cv::LINE_AA);
  }

  // FOV triangles: translucent fills, overlap highlight from a per-pixel coverage count.
  if (!data.fovs.empty()) {
    cv::Mat fill = mat.clone();
    cv::Mat count = cv::Mat::zeros(mat.size(), CV_8UC1);
    for (const FovTriangle& fov : data.fovs) {
      const cv::Point corners[3] = {ToPoint(pixel(fov.apex_W)), ToPoint(pixel(fov.far_left_W)),
                                    ToPoint(pixel(fov.far_right_W))};
      cv::fillConvexPoly(fill, corners, 3, Rgb(UavColour(fov.agent)), cv::LINE_8, kShift);
      cv::Mat one = cv::Mat::zeros(mat.size(), CV_8UC1);
      cv::fillConvexPoly(one, corners, 3, cv::Scalar(1), cv::LINE_8, kShift);
      count += one;
    }
    if (options.highlight_overlap) fill.setTo(cv::Scalar(255, 215, 0), count >= 2);
    cv::addWeighted(fill, options.fov_alpha, mat, 1.0 - options.fov_alpha, 0.0, mat);
    for (const FovTriangle& fov : data.fovs) {
      const cv::Point corners[3] = {ToPoint(pixel(fov.apex_W)), ToPoint(pixel(fov.far_left_W)),
                                    ToPoint(pixel(fov.far_right_W))};
      cv::polylines(mat, std::vector<std::vector<cv::Point>>{{corners[0], corners[1], corners[2]}},
                    true, Rgb(0.7 * UavColour(fov.agent)), 1, cv::LINE_AA, kShift);
    }
  }

  // Obstacles.
  const cv::Scalar obstacle(kFigureObstacleRgb[0], kFigureObstacleRgb[1], kFigureObstacleRgb[2]);
  for (const world_gen::Cylinder& c : world.cylinders) {
    const int radius = static_cast<int>(std::lround(c.radius * options.pixels_per_metre * kOne));
    cv::circle(mat, ToPoint(pixel2(c.center_W.x(), c.center_W.y())), radius, obstacle, cv::FILLED,
               cv::LINE_AA, kShift);
  }
  for (const world_gen::Box& b : world.boxes) {
    const Eigen::Rotation2Dd rot(b.yaw);
    std::vector<cv::Point> corners;
    for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const Eigen::Vector2d c = b.center_W.head<2>() +
                                rot * Eigen::Vector2d(sx * b.half_extents.x(), sy * b.half_extents.y());
      corners.push_back(ToPoint(pixel2(c.x(), c.y())));
    }
    cv::fillConvexPoly(mat, corners, obstacle, cv::LINE_AA, kShift);
  }

  // Trajectories and markers.
  for (size_t i = 0; i < data.trajectories.size(); ++i) {
    const int colour =
        i < data.colour_indices.size() ? data.colour_indices[i] : static_cast<int>(i);
    std::vector<cv::Point> points;
    for (const Eigen::Vector3d& p : data.trajectories[i]) points.push_back(ToPoint(pixel(p)));
    if (points.size() >= 2) {
      cv::polylines(mat, std::vector<std::vector<cv::Point>>{points}, false,
                    Rgb(UavColour(colour)), options.line_thickness_px, cv::LINE_AA, kShift);
    }
  }
  const int marker = static_cast<int>(std::lround(4 * kOne));
  for (size_t i = 0; i < data.uav_positions.size(); ++i) {
    cv::circle(mat, ToPoint(pixel(data.uav_positions[i])), marker, cv::Scalar(20, 20, 20), 1,
               cv::LINE_AA, kShift);
  }
  if (data.start_W) {
    cv::drawMarker(mat, ToPoint(pixel(*data.start_W)) / kOne, cv::Scalar(30, 30, 200),
                   cv::MARKER_SQUARE, 14, 2, cv::LINE_AA);
  }
  if (data.goal_W) {
    cv::drawMarker(mat, ToPoint(pixel(*data.goal_W)) / kOne, cv::Scalar(20, 160, 40),
                   cv::MARKER_STAR, 18, 2, cv::LINE_AA);
  }

  Image image = Image::Blank(mat.cols, mat.rows);
  std::copy(mat.datastart, mat.dataend, image.rgb.begin());
  return image;
}

}  // namespace canopy::render
