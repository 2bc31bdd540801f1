#include "vehicles/depth_camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <sstream>
#include <stdexcept>

namespace canopy::vehicles {
namespace {

// A removed ground return's free ray ends this far before the return, m (two 0.1 m cells).
constexpr double kGroundRayShortening = 0.2;

[[noreturn]] void Fail(const char* field, const std::string& what, double value) {
  std::ostringstream s;
  s << "DepthCameraParams::Validate: " << field << " " << what << ", got " << value;
  throw std::invalid_argument(s.str());
}

}  // namespace

Eigen::Isometry3d ForwardLevelCameraMount() {
  Eigen::Matrix3d R_BC;
  R_BC.col(0) = -Eigen::Vector3d::UnitY();
  R_BC.col(1) = -Eigen::Vector3d::UnitZ();
  R_BC.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_BC;
  return X;
}

void DepthCameraParams::Validate() const {
  if (!(fov_deg > 0.0 && fov_deg < 170.0)) Fail("fov_deg", "must be in (0, 170)", fov_deg);
  if (width_px < 1 || width_px > 640) Fail("width_px", "must be in [1, 640]", width_px);
  if (height_px < 1 || height_px > 480) Fail("height_px", "must be in [1, 480]", height_px);
  if (!(max_range > 0.0) || !std::isfinite(max_range)) {
    Fail("max_range", "must be finite and > 0", max_range);
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    Fail("rate_hz", "must be finite and > 0", rate_hz);
  if (!(noise_stddev_per_m2 >= 0.0) || !std::isfinite(noise_stddev_per_m2)) {
    Fail("noise_stddev_per_m2", "must be finite and >= 0", noise_stddev_per_m2);
  }
  if (!(dropout_probability >= 0.0 && dropout_probability < 1.0)) {
    Fail("dropout_probability", "must be in [0, 1)", dropout_probability);
  }
  if (!(ground_clearance >= 0.0) || !std::isfinite(ground_clearance)) {
    Fail("ground_clearance", "must be finite and >= 0", ground_clearance);
  }
  const Eigen::Matrix3d R = X_BC.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (!X_BC.matrix().allFinite() || ortho > 1e-9 || R.determinant() < 0.0) {
    Fail("X_BC", "must be a finite rigid transform (orthonormal, det +1); orthogonality error",
         ortho);
  }
}

DepthCamera::DepthCamera(const DepthCameraParams& params) : params_(params) {
  params_.Validate();
  const double half_fov = 0.5 * params_.fov_deg * std::numbers::pi / 180.0;
  focal_px_ = 0.5 * params_.width_px / std::tan(half_fov);
  const double cx = 0.5 * params_.width_px;
  const double cy = 0.5 * params_.height_px;
  dirs_C_.reserve(static_cast<std::size_t>(params_.width_px) * params_.height_px);
  for (int v = 0; v < params_.height_px; ++v) {
    for (int u = 0; u < params_.width_px; ++u) {
      dirs_C_.push_back(Eigen::Vector3d((u + 0.5 - cx) / focal_px_, (v + 0.5 - cy) / focal_px_, 1.0)
                            .normalized());
    }
  }
}

DepthFrame DepthCamera::Capture(const physics::World& world, const physics::BodyState& X_WB,
                                int own_body, double t, Rng* rng) const {
  DepthFrame frame;
  Capture(world, X_WB, own_body, t, rng, &frame);
  return frame;
}

void DepthCamera::Capture(const physics::World& world, const physics::BodyState& X_WB, int own_body,
                          double t, Rng* rng, DepthFrame* out) const {
  if (out == nullptr) throw std::invalid_argument("DepthCamera::Capture: frame is null");
  DepthFrame& frame = *out;
  const bool noisy = params_.noise_stddev_per_m2 > 0.0 || params_.dropout_probability > 0.0;
  if (noisy && rng == nullptr) {
    throw std::invalid_argument("DepthCamera::Capture: rng must not be null with noise or dropout");
  }
  const Eigen::Matrix3d R_WB = X_WB.q_WB.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_WC = R_WB * params_.X_BC.linear();
  frame.t = t;
  frame.origin_W = X_WB.p_W + R_WB * params_.X_BC.translation();
  frame.q_WC = Eigen::Quaterniond(R_WC).normalized();
  frame.width = params_.width_px;
  frame.height = params_.height_px;

  // Rays are cast in tiles of 16 x 16 pixels, each one culling chunk of World::CastRays: a
  // tile's rays span a narrow wedge, so few trunks are candidates (a block of 256 pixels in row
  // order spans the whole FOV). A ray's hit does not depend on its chunk. The outputs then go in
  // row order, as the pixels are.
  constexpr int kTile = 16;
  constexpr std::size_t kBlock = kTile * kTile;
  std::array<Eigen::Vector3d, kBlock> origins;
  origins.fill(frame.origin_W);
  std::array<Eigen::Vector3d, kBlock> dirs_W;
  std::array<physics::RayHit, kBlock> tile_hits;
  const std::size_t n = dirs_C_.size();
  thread_local std::vector<physics::RayHit> hits;  // per frame, reused
  hits.resize(n);
  const int width = params_.width_px, height = params_.height_px;
  for (int v0 = 0; v0 < height; v0 += kTile) {
    for (int u0 = 0; u0 < width; u0 += kTile) {
      const int tile_w = std::min(kTile, width - u0), tile_h = std::min(kTile, height - v0);
      std::size_t m = 0;
      for (int v = v0; v < v0 + tile_h; ++v) {
        for (int u = u0; u < u0 + tile_w; ++u) {
          dirs_W[m++] = R_WC * dirs_C_[static_cast<std::size_t>(v) * width + u];
        }
      }
      world.CastRays(std::span(origins.data(), m), std::span(dirs_W.data(), m), params_.max_range,
                     std::span(tile_hits.data(), m), own_body);
      m = 0;
      for (int v = v0; v < v0 + tile_h; ++v) {
        for (int u = u0; u < u0 + tile_w; ++u)
          hits[static_cast<std::size_t>(v) * width + u] = tile_hits[m++];
      }
    }
  }
  frame.depth.assign(n, 0.0f);
  frame.points_W.clear();
  frame.free_W.clear();
  const double min_z = world.ground_z() + params_.ground_clearance;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(hits[i].distance)) {
      // No return within max_range: the ray's whole length is free.
      frame.free_W.push_back(frame.origin_W + R_WC * dirs_C_[i] * params_.max_range);
      continue;
    }
    double z = hits[i].distance * dirs_C_[i].z();
    if (noisy) {
      if (params_.dropout_probability > 0.0 && rng->Bernoulli(params_.dropout_probability)) {
        continue;
      }
      if (params_.noise_stddev_per_m2 > 0.0) {
        z += rng->Normal(0.0, params_.noise_stddev_per_m2 * z * z);
        if (!(z > 0.0)) continue;
      }
    }
    frame.depth[i] = static_cast<float>(z);
    const Eigen::Vector3d dir_W = R_WC * dirs_C_[i];  // as the tile's ray was cast
    const Eigen::Vector3d p_W = frame.origin_W + dir_W * (z / dirs_C_[i].z());
    if (params_.remove_ground && (hits[i].hit_id == world_gen::kGroundId || p_W.z() < min_z)) {
      // Free up to a little short of the return, so that a trunk's foot is not cleared.
      const double free_length = (p_W - frame.origin_W).norm() - kGroundRayShortening;
      if (free_length > 0.0) frame.free_W.push_back(frame.origin_W + dir_W * free_length);
      continue;
    }
    frame.points_W.push_back(p_W);
  }
}

}  // namespace canopy::vehicles
