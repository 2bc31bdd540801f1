// Ray casting: a 160 x 120, 60 deg, 5 m depth-camera frame at flight height in the default
// forest, from several poses. Ours (broadphase culling + exact primitives) against one
// btCollisionWorld::rayTest per ray, in the same run.

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "common/random.h"
#include "physics/world.h"
#include "vehicles/depth_camera.h"
#include "world_gen/generators.h"

namespace canopy {
namespace {

struct CameraFrames {
  std::vector<std::vector<Eigen::Vector3d>> origins, dirs;
  std::vector<physics::BodyState> poses;
};

// Eight camera poses at 1 m inside the forest (fixed seed), rays as DepthCamera casts them.
const CameraFrames& Frames() {
  static const CameraFrames frames = [] {
    CameraFrames f;
    const vehicles::DepthCameraParams params;
    const double fpx = 0.5 * params.width_px / std::tan(0.5 * params.fov_deg * M_PI / 180.0);
    Rng rng(2024);
    for (int k = 0; k < 8; ++k) {
      physics::BodyState X;
      X.p_W = Eigen::Vector3d(rng.Uniform(-16, 16), rng.Uniform(-8, 8), 1.0);
      X.q_WB = Eigen::AngleAxisd(rng.Uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ());
      const Eigen::Matrix3d R_WC = X.q_WB.toRotationMatrix() * params.X_BC.linear();
      std::vector<Eigen::Vector3d> o, d;
      for (int v = 0; v < params.height_px; ++v) {
        for (int u = 0; u < params.width_px; ++u) {
          const Eigen::Vector3d d_C((u + 0.5 - 0.5 * params.width_px) / fpx,
                                    (v + 0.5 - 0.5 * params.height_px) / fpx, 1.0);
          o.push_back(X.p_W);
          d.push_back(R_WC * d_C.normalized());
        }
      }
      f.origins.push_back(std::move(o));
      f.dirs.push_back(std::move(d));
      f.poses.push_back(X);
    }
    return f;
  }();
  return frames;
}

const physics::World& Forest() {
  static const physics::World world(world_gen::GenerateForest(world_gen::ForestParams{}, 1).world);
  return world;
}

template <bool kBullet>
void RunRayCast(benchmark::State& state) {
  const physics::World& world = Forest();
  const CameraFrames& frames = Frames();
  std::vector<physics::RayHit> hits(frames.origins[0].size());
  std::size_t k = 0;
  std::int64_t rays = 0;
  for (auto _ : state) {
    if constexpr (kBullet) {
      world.CastRaysBulletRayTest(frames.origins[k], frames.dirs[k], 5.0, hits);
    } else {
      world.CastRays(frames.origins[k], frames.dirs[k], 5.0, hits);
    }
    benchmark::DoNotOptimize(hits.data());
    rays += static_cast<std::int64_t>(hits.size());
    k = (k + 1) % frames.origins.size();
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
}

void BM_RayCast_Canopy(benchmark::State& state) { RunRayCast<false>(state); }
void BM_RayCast_BulletRayTest(benchmark::State& state) { RunRayCast<true>(state); }
BENCHMARK(BM_RayCast_Canopy)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RayCast_BulletRayTest)->Unit(benchmark::kMillisecond);

// A whole DepthCamera::Capture (rays, depth image, point cloud), reusing the frame's buffers.
void BM_RayCast_DepthCameraCapture(benchmark::State& state) {
  const physics::World& world = Forest();
  const CameraFrames& frames = Frames();
  const vehicles::DepthCamera camera(vehicles::DepthCameraParams{});
  std::size_t k = 0;
  vehicles::DepthFrame f;
  for (auto _ : state) {
    camera.Capture(world, frames.poses[k], -1, 0.0, nullptr, &f);
    benchmark::DoNotOptimize(f.points_W.data());
    k = (k + 1) % frames.poses.size();
  }
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(camera.params().width_px) *
          camera.params().height_px,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RayCast_DepthCameraCapture)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace canopy
