#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/scene_frame.h"
#include "world_gen/world_description.h"

namespace canopy::render {

/// How a view places its camera.
enum class ViewKind {
  kChase,    ///< Perspective, behind and above the formation centroid, looking along its heading.
  kTopDown,  ///< Orthographic, straight down (W x to the right, W y up in the image).
  kFixed,    ///< Perspective from a fixed pose (ViewSpec::X_WC).
};

/// Parses "chase", "top" (or "topdown") and "fixed"; throws std::invalid_argument otherwise.
ViewKind ParseViewKind(const std::string& name);

/// One view of the scene.
struct ViewSpec {
  ViewKind kind = ViewKind::kChase;  ///< Camera placement.
  double horizontal_fov = 1.2;       ///< Perspective views: horizontal field of view, rad, (0, pi).
  double chase_distance = 9.0;       ///< Chase: distance behind the centroid (xy), m, > 0.
  double chase_height = 4.5;         ///< Chase: height above the centroid, m.
  double chase_look_ahead = 4.0;     ///< Chase: look at this far ahead of the centroid, m, >= 0.
  /// Top-down: follow the formation centroid with a square of this half width (m); <= 0 frames
  /// the world's bounds instead.
  double top_half_width = 0.0;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< Fixed: camera pose (C = OpenCV).
  double near = 0.1;                 ///< Near clip distance, m, > 0.
  double far = 200.0;                ///< Far clip distance, m, > near.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Camera of one view at one frame, ready for GL (W -> G view matrix, G -> clip projection).
struct ViewCamera {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();        ///< W -> G.
  Eigen::Matrix4d projection = Eigen::Matrix4d::Identity();  ///< G -> clip.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();    ///< Camera pose (C = OpenCV).
  Eigen::Vector3d eye_W = Eigen::Vector3d::Zero();           ///< For lighting, m.
  bool orthographic = false;
};

/// Formation centroid of the UAVs (W, m); the world's centre at flight height 1 m when empty.
Eigen::Vector3d FormationCentroid(const world_gen::WorldDescription& world,
                                  const SceneFrame& frame);

/// Unit heading (xy, W) of the formation: toward the centroid of the planned polylines' ends
/// when they are more than 0.5 m ahead, else toward the goal, else the UAVs' mean body x axis,
/// else +x.
Eigen::Vector3d FormationHeading(const world_gen::WorldDescription& world,
                                 const SceneFrame& frame);

/// The camera of `view` for `frame` on a `width` x `height` viewport (px).
ViewCamera ComputeViewCamera(const ViewSpec& view, const world_gen::WorldDescription& world,
                             const SceneFrame& frame, int width, int height);

}  // namespace canopy::render
