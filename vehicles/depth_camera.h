#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "common/random.h"
#include "physics/world.h"

namespace canopy::vehicles {

/// Camera mounting forward and level: camera z (optical axis) = body x, camera x = -body y,
/// camera y = -body z (OpenCV camera convention), at the body origin.
Eigen::Isometry3d ForwardLevelCameraMount();

/// Raycast depth camera settings.
struct DepthCameraParams {
  double fov_deg = 60.0;             ///< Horizontal field of view, deg, in (0, 170).
  int width_px = 160;                ///< Image width, px, 1..640.
  int height_px = 120;               ///< Image height, px, 1..480 (square pixels).
  double max_range = 5.0;            ///< Farthest return along a ray, m, > 0.
  double rate_hz = 15.0;             ///< Frame rate the simulation captures at, Hz, > 0.
  double noise_stddev_per_m2 = 0.0;  ///< Depth noise sigma = k d^2 (d the z-depth), 1/m, >= 0.
  double dropout_probability = 0.0;  ///< Probability a return is lost, in [0, 1).
  bool remove_ground =
      true;  ///< Drop ground returns (and points below the clearance) from the cloud.
  double ground_clearance = 0.1;  ///< Points lower than ground_z + this are dropped, m, >= 0.
  Eigen::Isometry3d X_BC = ForwardLevelCameraMount();  ///< Camera pose in the body frame.
  /// Throws std::invalid_argument naming the bad field and its value.
  void Validate() const;
};

/// One depth image with the cloud of its returns.
struct DepthFrame {
  double t = 0.0;                                            ///< Capture time, s.
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();        ///< Camera centre, m.
  Eigen::Quaterniond q_WC = Eigen::Quaterniond::Identity();  ///< Camera attitude (C to W).
  int width = 0;                                             ///< px.
  int height = 0;                                            ///< px.
  /// Row-major metric z-depth along camera z, m; 0 = no return.
  std::vector<float> depth;
  /// Returns in W, m (ground points removed when asked), row-major pixel order.
  std::vector<Eigen::Vector3d> points_W;
  /// Ends of the rays that met nothing to map, W, m, row-major pixel order: a pixel without a
  /// return ends at max_range, a removed ground return where it met the ground (space the ray
  /// crossed is free either way). Dropped pixels (dropout) are in neither list.
  std::vector<Eigen::Vector3d> free_W;
};

/// A pinhole depth camera that casts one exact ray per pixel centre through
/// physics::World::CastRays, so it sees exactly what is in view, occlusions included.
class DepthCamera {
 public:
  /// Validates `params` and precomputes the unit ray direction of every pixel in C.
  explicit DepthCamera(const DepthCameraParams& params);

  const DepthCameraParams& params() const { return params_; }
  /// Focal length, px (fx = fy).
  double focal_length_px() const { return focal_px_; }

  /// Captures a frame with the body at X_WB (its own body `own_body` is not seen; -1 for none).
  /// `rng` is required (non-null) when noise or dropout is enabled; draws are made in pixel
  /// order, so the same inputs and generator state give the same frame.
  DepthFrame Capture(const physics::World& world, const physics::BodyState& X_WB, int own_body,
                     double t, Rng* rng) const;
  /// Same, writing into `frame` (not null) and reusing its buffers' capacity.
  void Capture(const physics::World& world, const physics::BodyState& X_WB, int own_body, double t,
               Rng* rng, DepthFrame* frame) const;

 private:
  DepthCameraParams params_;
  double focal_px_ = 0.0;
  std::vector<Eigen::Vector3d> dirs_C_;  // unit, row-major
};

}  // namespace canopy::vehicles
