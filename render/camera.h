#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

namespace canopy::render {

/// Pinhole intrinsics in pixels. Image coordinates (u, v) are continuous: pixel (i, j) (column
/// i, row j from the top) covers [i, i + 1) x [j, j + 1), so its centre is (i + 0.5, j + 0.5).
/// Camera frame C is OpenCV's: z forward, x right, y down.
struct PinholeIntrinsics {
  double fx = 500.0;  ///< Focal length along u, px, > 0.
  double fy = 500.0;  ///< Focal length along v, px, > 0.
  double cx = 320.0;  ///< Principal point u, px.
  double cy = 240.0;  ///< Principal point v, px.
  int width = 640;    ///< Image width, px, > 0.
  int height = 480;   ///< Image height, px, > 0.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Square-pixel intrinsics with horizontal field of view `horizontal_fov` (rad, in (0, pi)) and
/// the principal point at the image centre.
PinholeIntrinsics IntrinsicsFromFov(double horizontal_fov, int width, int height);

/// Pinhole projection of a point in C: u = fx x / z + cx, v = fy y / z + cy. Empty when the point
/// is not in front of the camera (z <= 0).
std::optional<Eigen::Vector2d> ProjectPoint(const PinholeIntrinsics& intrinsics,
                                            const Eigen::Vector3d& p_C);

/// Projection of a world point seen by a camera with pose X_WC (C in W).
std::optional<Eigen::Vector2d> ProjectPoint(const PinholeIntrinsics& intrinsics,
                                            const Eigen::Isometry3d& X_WC,
                                            const Eigen::Vector3d& p_W);

/// The one conversion between the OpenCV camera frame C (x right, y down, z forward) and the
/// OpenGL camera frame G (x right, y up, z backward): a rotation by pi about x.
Eigen::Isometry3d X_CG();

/// Camera pose X_WC of a camera at `eye_W` looking at `target_W`, with image "up" as close to
/// `up_W` as possible. Throws std::invalid_argument when eye == target or the view direction
/// is parallel to up_W.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                         const Eigen::Vector3d& up_W = Eigen::Vector3d::UnitZ());

/// OpenGL view matrix (W -> G) of a camera with pose X_WC: (X_WC X_CG)^-1.
Eigen::Matrix4d ViewMatrix(const Eigen::Isometry3d& X_WC);

/// OpenGL projection matrix (G -> clip) that reproduces the pinhole model: a point with pixel
/// coordinates (u, v) lands at NDC x = 2 u / width - 1, y = 1 - 2 v / height. Depth maps
/// [near, far] (m, 0 < near < far) to NDC [-1, 1].
Eigen::Matrix4d PerspectiveProjection(const PinholeIntrinsics& intrinsics, double near,
                                      double far);

/// OpenGL orthographic projection of the box [-half_width, half_width] x
/// [-half_height, half_height] x [near, far] in front of the camera (m).
Eigen::Matrix4d OrthographicProjection(double half_width, double half_height, double near,
                                       double far);

}  // namespace canopy::render
