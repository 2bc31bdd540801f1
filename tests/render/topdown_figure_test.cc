#include "render/topdown_figure.h"

#include <gtest/gtest.h>

namespace canopy::render {
namespace {

world_gen::WorldDescription FigureWorld() {
  world_gen::WorldDescription world;
  world.bounds_min = Eigen::Vector2d(-10, -5);
  world.bounds_max = Eigen::Vector2d(10, 5);
  world_gen::Cylinder c;
  c.id = 0;
  c.center_W = Eigen::Vector2d(3.0, 2.0);
  c.radius = 0.5;
  world.cylinders.push_back(c);
  world_gen::Box b;
  b.id = 1;
  b.center_W = Eigen::Vector3d(-6.0, -2.0, 1.0);
  b.half_extents = Eigen::Vector3d(2.0, 0.2, 1.0);
  b.yaw = 0.5;
  world.boxes.push_back(b);
  return world;
}

bool IsColour(const Image& image, const Eigen::Vector2d& pixel, const unsigned char rgb[3]) {
  const std::uint8_t* p = image.At(static_cast<int>(pixel.x()), static_cast<int>(pixel.y()));
  return p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2];
}

TEST(TopDownFigureTest, ObstaclesAreDrawnWhereTheyAre) {
  const world_gen::WorldDescription world = FigureWorld();
  TopDownFigureOptions options;
  options.pixels_per_metre = 20.0;
  options.margin_px = 10;
  const Image image = DrawTopDownFigure(world, FlightFigureData{}, options);
  const Eigen::Vector2i size = FigureSize(world, options);
  EXPECT_EQ(image.width, size.x());
  EXPECT_EQ(image.height, size.y());
  EXPECT_EQ(image.width, 20 * 20 + 20);
  // Cylinder: its centre and a point 0.4 m (inside the 0.5 m radius) east are obstacle-coloured,
  // 0.7 m east is not.
  const auto px = [&](double x, double y) { return FigurePixel(world, options, {x, y, 0}); };
  EXPECT_TRUE(IsColour(image, px(3.0, 2.0), kFigureObstacleRgb));
  EXPECT_TRUE(IsColour(image, px(3.4, 2.0), kFigureObstacleRgb));
  EXPECT_TRUE(IsColour(image, px(3.0, 2.4), kFigureObstacleRgb));  // W y up in the figure.
  EXPECT_FALSE(IsColour(image, px(3.7, 2.0), kFigureObstacleRgb));
  EXPECT_FALSE(IsColour(image, px(3.0, 1.3), kFigureObstacleRgb));
  // Rotated wall: 1.5 m along its yawed long axis is inside, 1.5 m across it is not.
  const Eigen::Vector2d along = Eigen::Vector2d(std::cos(0.5), std::sin(0.5));
  const Eigen::Vector2d across = Eigen::Vector2d(-std::sin(0.5), std::cos(0.5));
  const Eigen::Vector2d c(-6.0, -2.0);
  const Eigen::Vector2d in = c + 1.5 * along;
  const Eigen::Vector2d out = c + 1.5 * across;
  EXPECT_TRUE(IsColour(image, px(in.x(), in.y()), kFigureObstacleRgb));
  EXPECT_FALSE(IsColour(image, px(out.x(), out.y()), kFigureObstacleRgb));
  // Far from everything (not on a grid line): background.
  EXPECT_TRUE(IsColour(image, px(7.3, -3.3), kFigureBackgroundRgb));
}

TEST(TopDownFigureTest, TrajectoriesAndOverlapsAreDrawn) {
  const world_gen::WorldDescription world = FigureWorld();
  TopDownFigureOptions options;
  options.fov_alpha = 1.0;  // Opaque fills make the overlap colour exact.
  FlightFigureData data;
  data.trajectories = {{{-8, 4, 1}, {8, 4, 1}}};
  data.colour_indices = {1};
  data.fovs.push_back(MakeFovTriangle(0, {-8, 1, 1}, -0.3, 1.0, 12.0));
  data.fovs.push_back(MakeFovTriangle(2, {-8, -3, 1}, 0.3, 1.0, 12.0));
  const Image image = DrawTopDownFigure(world, data, options);
  const auto at = [&](double x, double y) {
    const Eigen::Vector2d p = FigurePixel(world, options, {x, y, 0});
    const std::uint8_t* q = image.At(static_cast<int>(p.x()), static_cast<int>(p.y()));
    return Eigen::Vector3i(q[0], q[1], q[2]);
  };
  // The trajectory of colour index 1 (blue) along y = 4.
  const Eigen::Vector3i blue = (UavColour(1) * 255.0).array().round().cast<int>();
  EXPECT_LE((at(0.3, 4.0) - blue).cwiseAbs().maxCoeff(), 30) << at(0.3, 4.0).transpose();
  // Both triangles cover (0.3, -0.8): overlap yellow; only the first covers (-5.2, 0.3).
  EXPECT_EQ(at(0.3, -0.8), Eigen::Vector3i(255, 215, 0));
  const Eigen::Vector3i red = (UavColour(0) * 255.0).array().round().cast<int>();
  EXPECT_LE((at(-5.2, 0.3) - red).cwiseAbs().maxCoeff(), 2) << at(-5.2, 0.3).transpose();
}

TEST(TopDownFigureTest, BadOptionsThrow) {
  TopDownFigureOptions options;
  options.pixels_per_metre = 0.0;
  EXPECT_THROW(DrawTopDownFigure(FigureWorld(), {}, options), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::render
