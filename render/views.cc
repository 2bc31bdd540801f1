#include "render/views.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/check.h"

namespace canopy::render {

ViewKind ParseViewKind(const std::string& name) {
  if (name == "chase") return ViewKind::kChase;
  if (name == "top" || name == "topdown") return ViewKind::kTopDown;
  if (name == "fixed") return ViewKind::kFixed;
  throw std::invalid_argument("ParseViewKind: name = '" + name +
                              "' is not one of chase, top, topdown, fixed");
}

void ViewSpec::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("ViewSpec::Validate: " + field + " = " + std::to_string(value) +
                                " is out of range");
  };
  if (!(horizontal_fov > 0.0 && horizontal_fov < std::numbers::pi)) {
    fail("horizontal_fov", horizontal_fov);
  }
  if (!(chase_distance > 0.0)) fail("chase_distance", chase_distance);
  if (!std::isfinite(chase_height)) fail("chase_height", chase_height);
  if (!(chase_look_ahead >= 0.0)) fail("chase_look_ahead", chase_look_ahead);
  if (!std::isfinite(top_half_width)) fail("top_half_width", top_half_width);
  if (!(near > 0.0)) fail("near", near);
  if (!(far > near)) fail("far", far);
}

Eigen::Vector3d FormationCentroid(const world_gen::WorldDescription& world,
                                  const SceneFrame& frame) {
  if (frame.uavs.empty()) {
    const Eigen::Vector2d c = 0.5 * (world.bounds_min + world.bounds_max);
    return Eigen::Vector3d(c.x(), c.y(), world.ground_z + 1.0);
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const UavPose& uav : frame.uavs) sum += uav.p_W;
  return sum / static_cast<double>(frame.uavs.size());
}

Eigen::Vector3d FormationHeading(const world_gen::WorldDescription& world,
                                 const SceneFrame& frame) {
  const Eigen::Vector3d centroid = FormationCentroid(world, frame);
  auto flat = [](Eigen::Vector3d v) {
    v.z() = 0.0;
    return v;
  };
  Eigen::Vector3d ends = Eigen::Vector3d::Zero();
  int num_ends = 0;
  for (const auto& polyline : frame.planned) {
    if (polyline.empty()) continue;
    ends += polyline.back();
    ++num_ends;
  }
  if (num_ends > 0) {
    const Eigen::Vector3d d = flat(ends / num_ends - centroid);
    if (d.norm() > 0.5) return d.normalized();
  }
  if (frame.goal_W) {
    const Eigen::Vector3d d = flat(*frame.goal_W - centroid);
    if (d.norm() > 0.5) return d.normalized();
  }
  Eigen::Vector3d x_sum = Eigen::Vector3d::Zero();
  for (const UavPose& uav : frame.uavs) x_sum += flat(uav.q_WB * Eigen::Vector3d::UnitX());
  if (x_sum.norm() > 1e-6) return x_sum.normalized();
  return Eigen::Vector3d::UnitX();
}

ViewCamera ComputeViewCamera(const ViewSpec& view, const world_gen::WorldDescription& world,
                             const SceneFrame& frame, int width, int height) {
  view.Validate();
  CANOPY_REQUIRE(width > 0 && height > 0,
                 "viewport " << width << " x " << height << " must be positive");
  ViewCamera camera;
  const double aspect = static_cast<double>(width) / height;
  switch (view.kind) {
    case ViewKind::kChase: {
      const Eigen::Vector3d centroid = FormationCentroid(world, frame);
      const Eigen::Vector3d heading = FormationHeading(world, frame);
      const Eigen::Vector3d eye =
          centroid - view.chase_distance * heading + Eigen::Vector3d(0, 0, view.chase_height);
      camera.X_WC = LookAt(eye, centroid + view.chase_look_ahead * heading);
      break;
    }
    case ViewKind::kFixed:
      camera.X_WC = view.X_WC;
      break;
    case ViewKind::kTopDown: {
      Eigen::Vector2d center;
      double half_w = 0.0;
      double half_h = 0.0;
      if (view.top_half_width > 0.0) {
        center = FormationCentroid(world, frame).head<2>();
        half_w = view.top_half_width;
        half_h = half_w / aspect;
      } else {
        center = 0.5 * (world.bounds_min + world.bounds_max);
        const Eigen::Vector2d half = 0.5 * (world.bounds_max - world.bounds_min);
        // Fit the bounds inside the viewport, keeping square pixels.
        half_w = std::max(half.x(), half.y() * aspect);
        half_h = half_w / aspect;
      }
      const double top = world.ground_z + 100.0;
      // Looking down (z_C = -z_W) with image right = +x_W, image down = -y_W.
      Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
      X_WC.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      X_WC.translation() = Eigen::Vector3d(center.x(), center.y(), top);
      camera.X_WC = X_WC;
      camera.view = ViewMatrix(X_WC);
      camera.projection = OrthographicProjection(half_w, half_h, 1.0, 200.0);
      camera.eye_W = X_WC.translation();
      camera.orthographic = true;
      return camera;
    }
  }
  const PinholeIntrinsics k = IntrinsicsFromFov(view.horizontal_fov, width, height);
  camera.view = ViewMatrix(camera.X_WC);
  camera.projection = PerspectiveProjection(k, view.near, view.far);
  camera.eye_W = camera.X_WC.translation();
  return camera;
}

}  // namespace canopy::render
