#include "vehicles/depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>

#include "world_gen/generators.h"

namespace canopy::vehicles {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

world_gen::Cylinder Tree(int id, double x, double y, double radius) {
  world_gen::Cylinder c;
  c.id = id;
  c.center_W = Eigen::Vector2d(x, y);
  c.radius = radius;
  c.height = 4.0;
  return c;
}

// Independent analytic reference: ray o + t d (unit d) against an infinite vertical cylinder,
// capped at z in [0, h], and the ground z = 0.
double AnalyticDistance(const world_gen::Cylinder& c, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& d) {
  double best = kInf;
  if (d.z() < 0.0) best = -o.z() / d.z();
  const Eigen::Vector2d m = o.head<2>() - c.center_W;
  const Eigen::Vector2d dd = d.head<2>();
  const double a = dd.squaredNorm(), b = m.dot(dd), cc = m.squaredNorm() - c.radius * c.radius;
  const double disc = b * b - a * cc;
  if (a > 0.0 && disc >= 0.0) {
    const double t = (-b - std::sqrt(disc)) / a;
    const double z = o.z() + t * d.z();
    if (t >= 0.0 && z >= 0.0 && z <= c.height) best = std::min(best, t);
  }
  return best;
}

physics::BodyState Pose(const Eigen::Vector3d& p_W, double yaw) {
  physics::BodyState s;
  s.p_W = p_W;
  s.q_WB = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  return s;
}

TEST(DepthCameraTest, SingleCylinderDepthMatchesTheAnalyticDistanceAtEveryPixel) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  const world_gen::Cylinder tree = Tree(3, 2.5, 0.4, 0.5);
  w.cylinders.push_back(tree);
  const physics::World world(w);
  DepthCameraParams p;
  p.remove_ground = false;
  const DepthCamera camera(p);
  const physics::BodyState X_WB = Pose(Eigen::Vector3d(0.0, 0.0, 1.2), 0.1);
  const DepthFrame f = camera.Capture(world, X_WB, -1, 0.5, nullptr);
  ASSERT_EQ(f.width, 160);
  ASSERT_EQ(f.height, 120);
  ASSERT_EQ(f.depth.size(), 160u * 120u);
  EXPECT_EQ(f.t, 0.5);
  const Eigen::Matrix3d R_WC = f.q_WC.toRotationMatrix();
  // The forward-level mount: optical axis = body x.
  EXPECT_NEAR((R_WC.col(2) - X_WB.q_WB * Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  const double fpx = 80.0 / std::tan(M_PI / 6.0);
  int num_tree = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      const Eigen::Vector3d d_C =
          Eigen::Vector3d((u + 0.5 - 80.0) / fpx, (v + 0.5 - 60.0) / fpx, 1.0).normalized();
      const Eigen::Vector3d d_W = R_WC * d_C;
      const double t = AnalyticDistance(tree, f.origin_W, d_W);
      const float depth = f.depth[v * f.width + u];
      if (t > p.max_range) {
        ASSERT_EQ(depth, 0.0f) << u << "," << v;
      } else {
        ASSERT_NEAR(depth, t * d_C.z(), 2e-6) << u << "," << v;
        const Eigen::Vector3d hit = f.origin_W + t * d_W;
        if (hit.z() > 1e-6) ++num_tree;
      }
    }
  }
  EXPECT_GT(num_tree, 2000);  // the trunk fills a good part of the view
  EXPECT_EQ(f.points_W.size(), static_cast<std::size_t>(std::count_if(
                                   f.depth.begin(), f.depth.end(), [](float z) { return z > 0; })));
}

TEST(DepthCameraTest, ACylinderHiddenBehindAnotherIsNotSeen) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  w.cylinders.push_back(Tree(1, 2.0, 0.0, 0.6));  // in front
  w.cylinders.push_back(Tree(2, 4.0, 0.0, 0.3));  // behind it, narrower in view
  const DepthCamera camera(DepthCameraParams{});
  auto count_near = [&](const world_gen::WorldDescription& world_desc,
                        const world_gen::Cylinder& c) {
    const physics::World world(world_desc);
    const DepthFrame f =
        camera.Capture(world, Pose(Eigen::Vector3d(0, 0, 1), 0.0), -1, 0.0, nullptr);
    int n = 0;
    for (const Eigen::Vector3d& p : f.points_W) {
      if (std::abs((p.head<2>() - c.center_W).norm() - c.radius) < 1e-6) ++n;
    }
    return n;
  };
  EXPECT_EQ(count_near(w, w.cylinders[1]), 0);
  EXPECT_GT(count_near(w, w.cylinders[0]), 1000);
  // Control: moved aside, the same trunk is seen.
  world_gen::WorldDescription w2 = w;
  w2.cylinders[1].center_W.y() = 1.5;
  EXPECT_GT(count_near(w2, w2.cylinders[1]), 100);
}

TEST(DepthCameraTest, RemovesGroundAndIgnoresItsOwnBody) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  physics::World world(w);
  physics::RigidBodyParams body;
  body.collision_radius = 0.3;
  body.collision_height = 0.1;
  const int own = world.AddBody(body, Pose(Eigen::Vector3d(0, 0, 1), 0.0));
  const int other = world.AddBody(body, Pose(Eigen::Vector3d(2, 0, 1), 0.0));
  DepthCameraParams p;
  const DepthCamera camera(p);
  const DepthFrame f = camera.Capture(world, world.GetBodyState(own), own, 0.0, nullptr);
  int ground_pixels = 0;
  for (float z : f.depth) ground_pixels += z > 0.0f;
  EXPECT_GT(ground_pixels, 5000);  // the ground is in the depth image
  ASSERT_FALSE(f.points_W.empty());
  for (const Eigen::Vector3d& p_W : f.points_W) {
    EXPECT_GE(p_W.z(), p.ground_clearance);  // but not in the cloud
    // Only the other body's rim (radius 0.3 about (2, 0)).
    EXPECT_NEAR((p_W.head<2>() - Eigen::Vector2d(2.0, 0.0)).norm(), 0.3, 1e-6);
  }
  (void)other;
  p.remove_ground = false;
  const DepthFrame g = DepthCamera(p).Capture(world, world.GetBodyState(own), own, 0.0, nullptr);
  EXPECT_EQ(g.points_W.size(), static_cast<std::size_t>(ground_pixels));
  EXPECT_GT(g.points_W.size(), f.points_W.size() + 4000);
}

// Every pixel is either a return or a free ray: a pixel without a return within max_range ends
// its free ray at max_range along its direction, a removed ground return 0.2 m short of the
// ground (two 0.1 m cells, so that no surface the ray met is cleared).
TEST(DepthCameraTest, PixelsWithoutAReturnAndGroundReturnsAreFreeRays) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  physics::World world(w);
  physics::RigidBodyParams body;
  const int own = world.AddBody(body, Pose(Eigen::Vector3d(0, 0, 1), 0.0));
  DepthCameraParams p;
  const DepthCamera camera(p);
  const DepthFrame f = camera.Capture(world, world.GetBodyState(own), own, 0.0, nullptr);
  ASSERT_TRUE(f.points_W.empty());  // an empty world: nothing but ground
  EXPECT_EQ(f.free_W.size(), f.depth.size());
  int at_range = 0, short_of_ground = 0;
  for (const Eigen::Vector3d& e : f.free_W) {
    const double length = (e - f.origin_W).norm();
    if (std::abs(length - p.max_range) < 1e-6) {
      ++at_range;
    } else {
      // On the ray to the ground: 0.2 m before z = 0 along it.
      const Eigen::Vector3d dir = (e - f.origin_W) / length;
      ASSERT_LT(dir.z(), 0.0);
      const double to_ground = -f.origin_W.z() / dir.z();
      EXPECT_NEAR(length, to_ground - 0.2, 1e-6);
      ++short_of_ground;
    }
  }
  int ground_pixels = 0;
  for (float z : f.depth) ground_pixels += z > 0.0f;
  EXPECT_EQ(short_of_ground, ground_pixels);
  EXPECT_EQ(at_range + ground_pixels, static_cast<int>(f.depth.size()));
  EXPECT_GT(at_range, 0);
}

TEST(DepthCameraTest, NoiseAndDropoutAreSeededAndScaleWithRange) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  w.boxes.push_back({});
  w.boxes.back().id = 9;
  w.boxes.back().center_W = Eigen::Vector3d(4.0, 0.0, 2.0);
  w.boxes.back().half_extents = Eigen::Vector3d(0.1, 10.0, 2.0);  // a wall 3.9 m ahead
  const physics::World world(w);
  DepthCameraParams p;
  p.noise_stddev_per_m2 = 0.002;
  p.dropout_probability = 0.1;
  const DepthCamera camera(p);
  const physics::BodyState X = Pose(Eigen::Vector3d(0, 0, 2), 0.0);
  EXPECT_THROW(camera.Capture(world, X, -1, 0.0, nullptr), std::invalid_argument);
  Rng rng_a(5), rng_b(5);
  const DepthFrame a = camera.Capture(world, X, -1, 0.0, &rng_a);
  const DepthFrame b = camera.Capture(world, X, -1, 0.0, &rng_b);
  ASSERT_EQ(a.depth.size(), b.depth.size());
  EXPECT_EQ(0, std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)));
  // The wall's z-depth is 3.9 m everywhere: noise sigma = 0.002 * 3.9^2 = 0.0304 m.
  double sum = 0.0, sum2 = 0.0;
  int n = 0, dropped = 0;
  for (float z : a.depth) {
    if (z == 0.0f) {
      ++dropped;
      continue;
    }
    sum += z - 3.9;
    sum2 += (z - 3.9) * (z - 3.9);
    ++n;
  }
  const double mean = sum / n;
  const double sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.002);
  EXPECT_NEAR(sigma, 0.002 * 3.9 * 3.9, 0.002);
  EXPECT_NEAR(static_cast<double>(dropped) / a.depth.size(), 0.1, 0.01);
}

TEST(DepthCameraTest, MountOffsetAndPitchAreApplied) {
  const physics::World world(world_gen::GenerateEmpty({}).world);
  DepthCameraParams p;
  p.width_px = 2;  // the optical axis falls between the 2 x 2 pixel centres
  p.height_px = 2;
  p.max_range = 20.0;
  p.remove_ground = false;
  const double pitch = 0.5;  // camera tilted down by 0.5 rad about body y
  p.X_BC = Eigen::Translation3d(0.1, 0.0, 0.05) *
           Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * ForwardLevelCameraMount();
  const DepthCamera camera(p);
  const physics::BodyState X = Pose(Eigen::Vector3d(1.0, 2.0, 1.0), M_PI / 2);
  const DepthFrame f = camera.Capture(world, X, -1, 0.0, nullptr);
  // Body yawed 90 deg: body x is W y, so the mount offset lands at (1, 2.1, 1.05).
  EXPECT_NEAR((f.origin_W - Eigen::Vector3d(1.0, 2.1, 1.05)).norm(), 0.0, 1e-12);
  const Eigen::Vector3d axis_W = f.q_WC * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR((axis_W - Eigen::Vector3d(0.0, std::cos(pitch), -std::sin(pitch))).norm(), 0.0,
              1e-12);
  // Each pixel's ray meets the ground at z-depth h / (sin of its depression) * cos(off-axis).
  const Eigen::Matrix3d R_WC = f.q_WC.toRotationMatrix();
  const double fpx = camera.focal_length_px();
  for (int v = 0; v < 2; ++v) {
    for (int u = 0; u < 2; ++u) {
      const Eigen::Vector3d d_C =
          Eigen::Vector3d((u + 0.5 - 1.0) / fpx, (v + 0.5 - 1.0) / fpx, 1.0).normalized();
      const Eigen::Vector3d d_W = R_WC * d_C;
      const double t = 1.05 / -d_W.z();
      EXPECT_NEAR(f.depth[v * 2 + u], t * d_C.z(), 2e-6);
    }
  }
}

TEST(DepthCameraParamsTest, RejectsBadFieldsNamingThem) {
  auto expect_named = [](const std::function<void(DepthCameraParams&)>& edit,
                         const std::string& name) {
    DepthCameraParams p;
    edit(p);
    try {
      DepthCamera camera(p);
      ADD_FAILURE() << "expected an error naming " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  expect_named([](auto& p) { p.fov_deg = 0.0; }, "fov_deg");
  expect_named([](auto& p) { p.width_px = 641; }, "width_px");
  expect_named([](auto& p) { p.height_px = 0; }, "height_px");
  expect_named([](auto& p) { p.max_range = -1.0; }, "max_range");
  expect_named([](auto& p) { p.rate_hz = 0.0; }, "rate_hz");
  expect_named([](auto& p) { p.noise_stddev_per_m2 = -0.1; }, "noise_stddev_per_m2");
  expect_named([](auto& p) { p.dropout_probability = 1.0; }, "dropout_probability");
  expect_named([](auto& p) { p.ground_clearance = -0.1; }, "ground_clearance");
  expect_named([](auto& p) { p.X_BC.linear() *= 2.0; }, "X_BC");
  DepthCameraParams big;
  big.width_px = 640;
  big.height_px = 480;
  EXPECT_NO_THROW(DepthCamera{big});
}

}  // namespace
}  // namespace canopy::vehicles
