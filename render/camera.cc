#include "render/camera.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::render {

void PinholeIntrinsics::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("PinholeIntrinsics::Validate: " + field + " = " +
                                std::to_string(value) + " is out of range");
  };
  if (!(fx > 0.0) || !std::isfinite(fx)) fail("fx", fx);
  if (!(fy > 0.0) || !std::isfinite(fy)) fail("fy", fy);
  if (!std::isfinite(cx)) fail("cx", cx);
  if (!std::isfinite(cy)) fail("cy", cy);
  if (width <= 0) fail("width", width);
  if (height <= 0) fail("height", height);
}

PinholeIntrinsics IntrinsicsFromFov(double horizontal_fov, int width, int height) {
  CANOPY_REQUIRE(horizontal_fov > 0.0 && horizontal_fov < std::numbers::pi,
                 "horizontal_fov = " << horizontal_fov << " rad must be in (0, pi)");
  CANOPY_REQUIRE(width > 0 && height > 0,
                 "width x height = " << width << " x " << height << " must be positive");
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / std::tan(0.5 * horizontal_fov);
  k.fy = k.fx;
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  return k;
}

std::optional<Eigen::Vector2d> ProjectPoint(const PinholeIntrinsics& intrinsics,
                                            const Eigen::Vector3d& p_C) {
  if (!(p_C.z() > 0.0)) return std::nullopt;
  return Eigen::Vector2d(intrinsics.fx * p_C.x() / p_C.z() + intrinsics.cx,
                         intrinsics.fy * p_C.y() / p_C.z() + intrinsics.cy);
}

std::optional<Eigen::Vector2d> ProjectPoint(const PinholeIntrinsics& intrinsics,
                                            const Eigen::Isometry3d& X_WC,
                                            const Eigen::Vector3d& p_W) {
  return ProjectPoint(intrinsics, Eigen::Vector3d(X_WC.inverse() * p_W));
}

Eigen::Isometry3d X_CG() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return X;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                         const Eigen::Vector3d& up_W) {
  const Eigen::Vector3d forward = target_W - eye_W;
  CANOPY_REQUIRE(forward.norm() > 1e-9, "eye_W and target_W coincide");
  const Eigen::Vector3d z_C = forward.normalized();
  const Eigen::Vector3d x_C_raw = z_C.cross(up_W);
  CANOPY_REQUIRE(x_C_raw.norm() > 1e-9 * up_W.norm() && up_W.norm() > 0.0,
                 "view direction is parallel to up_W");
  const Eigen::Vector3d x_C = x_C_raw.normalized();
  const Eigen::Vector3d y_C = z_C.cross(x_C);  // Image down.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear().col(0) = x_C;
  X_WC.linear().col(1) = y_C;
  X_WC.linear().col(2) = z_C;
  X_WC.translation() = eye_W;
  return X_WC;
}

Eigen::Matrix4d ViewMatrix(const Eigen::Isometry3d& X_WC) {
  const Eigen::Isometry3d X_WG = X_WC * X_CG();
  return X_WG.inverse().matrix();
}

Eigen::Matrix4d PerspectiveProjection(const PinholeIntrinsics& intrinsics, double near,
                                      double far) {
  intrinsics.Validate();
  CANOPY_REQUIRE(near > 0.0 && far > near, "near = " << near << ", far = " << far
                                                    << " must satisfy 0 < near < far");
  const double w = intrinsics.width;
  const double h = intrinsics.height;
  // A point in G has z_G = -z_C, x_G = x_C, y_G = -y_C; the clip w is z_C = -z_G.
  // x_ndc = 2 u / w - 1 = (2 fx / w) x_C / z_C + (2 cx / w - 1).
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2.0 * intrinsics.fx / w;
  p(0, 2) = -(2.0 * intrinsics.cx / w - 1.0);
  // y_ndc = 1 - 2 v / h = -(2 fy / h) y_C / z_C + (1 - 2 cy / h), with y_C = -y_G.
  p(1, 1) = 2.0 * intrinsics.fy / h;
  p(1, 2) = -(1.0 - 2.0 * intrinsics.cy / h);
  p(2, 2) = -(far + near) / (far - near);
  p(2, 3) = -2.0 * far * near / (far - near);
  p(3, 2) = -1.0;
  return p;
}

Eigen::Matrix4d OrthographicProjection(double half_width, double half_height, double near,
                                       double far) {
  CANOPY_REQUIRE(half_width > 0.0 && half_height > 0.0,
                 "half_width = " << half_width << ", half_height = " << half_height
                                 << " must be positive");
  CANOPY_REQUIRE(far > near, "near = " << near << ", far = " << far << " must satisfy near < far");
  Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
  p(0, 0) = 1.0 / half_width;
  p(1, 1) = 1.0 / half_height;
  p(2, 2) = -2.0 / (far - near);
  p(2, 3) = -(far + near) / (far - near);
  return p;
}

}  // namespace canopy::render
