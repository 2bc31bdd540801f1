#pragma once

// CPU side of the renderer: turns plain scene data into instance lists and vertex arrays.
// No GL here, so the geometry is testable without a context.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "render/scene_frame.h"
#include "world_gen/world_description.h"

namespace canopy::render {

/// One instanced mesh draw: column-major model matrix (object -> W) and RGBA colour.
struct MeshInstance {
  float model[16];   ///< Column-major 4x4.
  float colour[4];   ///< RGBA in [0, 1].
};

/// A vertex of a coloured line or triangle, W.
struct ColouredVertex {
  float position[3];  ///< m.
  float colour[4];    ///< RGBA in [0, 1].
};

/// Appearance of the dynamic scene.
struct SceneStyle {
  double uav_scale = 1.5;          ///< Airframe drawn this many times its real size, > 0.
  double arm_length = 0.2;         ///< Centre to rotor axis, m (before uav_scale), > 0.
  double rotor_radius = 0.1;       ///< m (before uav_scale), > 0.
  double gmm_sigma = 2.0;          ///< Ellipsoids drawn at this many standard deviations, > 0.
  double fov_alpha = 0.22;         ///< Opacity of FOV frusta and ground triangles, [0, 1].
  double ground_offset = 0.02;     ///< FOV ground triangles float this high above ground, m.
  /// Trunk colour, RGB [0, 1]; each trunk's shade varies slightly with its id.
  Eigen::Vector3d tree_colour = Eigen::Vector3d(0.45, 0.32, 0.20);
  Eigen::Vector3d wall_colour = Eigen::Vector3d(0.62, 0.60, 0.57);  ///< RGB [0, 1].
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Static world: trunks (unit cylinder instances) and walls (unit box instances).
struct WorldInstances {
  std::vector<MeshInstance> cylinders;
  std::vector<MeshInstance> boxes;
};

/// A run of consecutive vertices drawn as a line strip.
struct LineStrip {
  int first = 0;  ///< Index of the first vertex.
  int count = 0;  ///< Number of vertices, >= 2.
};

/// Dynamic geometry of one frame.
struct FrameGeometry {
  std::vector<MeshInstance> boxes;                ///< Opaque: UAV bodies, arms, blades.
  std::vector<MeshInstance> spheres;              ///< Opaque: goal marker.
  std::vector<MeshInstance> rotor_discs;          ///< Translucent unit cylinders.
  std::vector<MeshInstance> ellipsoids;           ///< Translucent unit spheres.
  std::vector<ColouredVertex> line_vertices;      ///< Planned paths, trails, frustum edges.
  std::vector<LineStrip> line_strips;
  std::vector<ColouredVertex> fov_ground;         ///< Triangles on the ground, 3 per FOV.
  std::vector<ColouredVertex> frusta;             ///< Translucent frustum faces (triangles).
};

/// Instance of the unit cylinder (radius 1, z in [0, 1]) or cube ([-1, 1]^3) at model X_WO
/// scaled by `scale` along the object axes.
MeshInstance MakeInstance(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& scale,
                          const Eigen::Vector4d& colour);

/// Trunk and wall instances of `world`.
WorldInstances BuildWorldInstances(const world_gen::WorldDescription& world,
                                   const SceneStyle& style);

/// Everything dynamic in `frame`. Rotor blade angles are rotor_speeds * frame.t.
FrameGeometry BuildFrameGeometry(const SceneFrame& frame, double ground_z,
                                 const SceneStyle& style);

}  // namespace canopy::render
