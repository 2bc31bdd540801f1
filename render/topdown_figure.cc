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

cv::Scalar Rgb(const Eigen::Vector3d& c) {
  return cv::Scalar(255 * c.x(), 255 * c.y(), 255 * c.z());
}

cv::Scalar Rgb(const unsigned char (&rgb)[3]) { return cv::Scalar(rgb[0], rgb[1], rgb[2]); }

// The figure's marks: colours (RGB, the figure's channel order) and sizes.
constexpr unsigned char kGridRgb[3] = {225, 225, 225};
constexpr unsigned char kLabelRgb[3] = {120, 120, 120};
constexpr unsigned char kOverlapRgb[3] = {255, 215, 0};  // inside >= 2 FOV triangles
constexpr unsigned char kUavMarkerRgb[3] = {20, 20, 20};
constexpr unsigned char kStartRgb[3] = {30, 30, 200};
constexpr unsigned char kGoalRgb[3] = {20, 160, 40};
constexpr double kLabelFontScale = 0.4;
constexpr int kLabelChars = 32;  // buffer of an axis label's text
// Where an axis label's text starts, px from its grid line's end: x labels under the bottom
// edge, y labels left of the left edge.
constexpr int kXLabelOffsetPx[2] = {-8, 18};
constexpr int kYLabelOffsetPx[2] = {-28, 4};
constexpr double kFovOutlineShade = 0.7;  // an outline's colour: this times its UAV's colour
constexpr double kUavMarkerRadiusPx = 4.0;
constexpr int kStartMarkerSizePx = 14;
constexpr int kGoalMarkerSizePx = 18;
constexpr int kMarkerThicknessPx = 2;

// Draws on `mat` the figure of one world with one set of options.
class FigureCanvas {
 public:
  FigureCanvas(const world_gen::WorldDescription& world, const TopDownFigureOptions& options,
               cv::Mat* mat)
      : world_(world), options_(options), mat_(*mat) {}

  // Grid lines every grid_spacing, labelled with their coordinate on the bottom and left edges.
  void DrawGrid() {
    const double g = options_.grid_spacing;
    const Eigen::Vector2d& lo = world_.bounds_min;
    const Eigen::Vector2d& hi = world_.bounds_max;
    for (double x = std::ceil(lo.x() / g) * g; x <= hi.x(); x += g) {
      cv::line(mat_, ToPoint(PixelAt(x, lo.y())), ToPoint(PixelAt(x, hi.y())), Rgb(kGridRgb), 1,
               cv::LINE_AA, kShift);
      DrawLabel(x, PixelAt(x, lo.y()), kXLabelOffsetPx);
    }
    for (double y = std::ceil(lo.y() / g) * g; y <= hi.y(); y += g) {
      cv::line(mat_, ToPoint(PixelAt(lo.x(), y)), ToPoint(PixelAt(hi.x(), y)), Rgb(kGridRgb), 1,
               cv::LINE_AA, kShift);
      DrawLabel(y, PixelAt(lo.x(), y), kYLabelOffsetPx);
    }
  }

  // FOV triangles: translucent fills, the overlap highlighted from a per-pixel coverage count,
  // then the outlines.
  void DrawFovs(const std::vector<FovTriangle>& fovs) {
    if (fovs.empty()) return;
    cv::Mat fill = mat_.clone();
    cv::Mat count = cv::Mat::zeros(mat_.size(), CV_8UC1);
    for (const FovTriangle& fov : fovs) {
      const cv::Point corners[3] = {PointAt(fov.apex_W), PointAt(fov.far_left_W),
                                    PointAt(fov.far_right_W)};
      cv::fillConvexPoly(fill, corners, 3, Rgb(UavColour(fov.agent)), cv::LINE_8, kShift);
      cv::Mat one = cv::Mat::zeros(mat_.size(), CV_8UC1);
      cv::fillConvexPoly(one, corners, 3, cv::Scalar(1), cv::LINE_8, kShift);
      count += one;
    }
    if (options_.highlight_overlap) fill.setTo(Rgb(kOverlapRgb), count >= 2);
    cv::addWeighted(fill, options_.fov_alpha, mat_, 1.0 - options_.fov_alpha, 0.0, mat_);
    for (const FovTriangle& fov : fovs) {
      const cv::Point corners[3] = {PointAt(fov.apex_W), PointAt(fov.far_left_W),
                                    PointAt(fov.far_right_W)};
      cv::polylines(mat_, std::vector<std::vector<cv::Point>>{{corners[0], corners[1], corners[2]}},
                    true, Rgb(kFovOutlineShade * UavColour(fov.agent)), 1, cv::LINE_AA, kShift);
    }
  }

  // Cylinders as filled discs, boxes as filled rotated rectangles.
  void DrawObstacles() {
    const cv::Scalar obstacle = Rgb(kFigureObstacleRgb);
    for (const world_gen::Cylinder& c : world_.cylinders) {
      const int radius = static_cast<int>(std::lround(c.radius * options_.pixels_per_metre * kOne));
      cv::circle(mat_, ToPoint(PixelAt(c.center_W.x(), c.center_W.y())), radius, obstacle,
                 cv::FILLED, cv::LINE_AA, kShift);
    }
    for (const world_gen::Box& b : world_.boxes) {
      const Eigen::Rotation2Dd rot(b.yaw);
      std::vector<cv::Point> corners;
      for (const auto& [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        const Eigen::Vector2d c =
            b.center_W.head<2>() +
            rot * Eigen::Vector2d(sx * b.half_extents.x(), sy * b.half_extents.y());
        corners.push_back(ToPoint(PixelAt(c.x(), c.y())));
      }
      cv::fillConvexPoly(mat_, corners, obstacle, cv::LINE_AA, kShift);
    }
  }

  // Each trajectory as a polyline in its palette colour.
  void DrawTrajectories(const FlightFigureData& data) {
    for (size_t i = 0; i < data.trajectories.size(); ++i) {
      const int colour =
          i < data.colour_indices.size() ? data.colour_indices[i] : static_cast<int>(i);
      std::vector<cv::Point> points;
      for (const Eigen::Vector3d& p : data.trajectories[i]) points.push_back(PointAt(p));
      if (points.size() >= 2) {
        cv::polylines(mat_, std::vector<std::vector<cv::Point>>{points}, false,
                      Rgb(UavColour(colour)), options_.line_thickness_px, cv::LINE_AA, kShift);
      }
    }
  }

  // Rings at the UAV positions, a square at the start and a star at the goal.
  void DrawMarkers(const FlightFigureData& data) {
    const int marker = static_cast<int>(std::lround(kUavMarkerRadiusPx * kOne));
    for (size_t i = 0; i < data.uav_positions.size(); ++i) {
      cv::circle(mat_, PointAt(data.uav_positions[i]), marker, Rgb(kUavMarkerRgb), 1, cv::LINE_AA,
                 kShift);
    }
    if (data.start_W) {
      cv::drawMarker(mat_, PointAt(*data.start_W) / kOne, Rgb(kStartRgb), cv::MARKER_SQUARE,
                     kStartMarkerSizePx, kMarkerThicknessPx, cv::LINE_AA);
    }
    if (data.goal_W) {
      cv::drawMarker(mat_, PointAt(*data.goal_W) / kOne, Rgb(kGoalRgb), cv::MARKER_STAR,
                     kGoalMarkerSizePx, kMarkerThicknessPx, cv::LINE_AA);
    }
  }

 private:
  Eigen::Vector2d PixelAt(double x, double y) const {
    return FigurePixel(world_, options_, Eigen::Vector3d(x, y, 0.0));
  }
  cv::Point PointAt(const Eigen::Vector3d& p_W) const {
    return ToPoint(FigurePixel(world_, options_, p_W));
  }
  // The coordinate `value` as text, starting `offset_px` from `pixel`.
  void DrawLabel(double value, const Eigen::Vector2d& pixel, const int (&offset_px)[2]) {
    char text[kLabelChars];
    std::snprintf(text, sizeof(text), "%g", value);
    cv::putText(mat_, text,
                cv::Point(static_cast<int>(pixel.x()) + offset_px[0],
                          static_cast<int>(pixel.y()) + offset_px[1]),
                cv::FONT_HERSHEY_SIMPLEX, kLabelFontScale, Rgb(kLabelRgb), 1, cv::LINE_AA);
  }

  const world_gen::WorldDescription& world_;
  const TopDownFigureOptions& options_;
  cv::Mat& mat_;
};

}  // namespace

Image DrawTopDownFigure(const world_gen::WorldDescription& world, const FlightFigureData& data,
                        const TopDownFigureOptions& options) {
  options.Validate();
  const Eigen::Vector2i size = FigureSize(world, options);
  // Drawn directly in RGB order.
  cv::Mat mat(size.y(), size.x(), CV_8UC3, Rgb(kFigureBackgroundRgb));
  FigureCanvas canvas(world, options, &mat);
  canvas.DrawGrid();
  canvas.DrawFovs(data.fovs);
  canvas.DrawObstacles();
  canvas.DrawTrajectories(data);
  canvas.DrawMarkers(data);
  Image image = Image::Blank(mat.cols, mat.rows);
  std::copy(mat.datastart, mat.dataend, image.rgb.begin());
  return image;
}

}  // namespace canopy::render
