#pragma once

#include "render/scene_frame.h"
#include "world_gen/generators.h"

namespace canopy::render {

/// A synthetic, deterministic formation flight for benchmarks, documentation frames and smoke
/// tests of the video path: `num_uavs` UAVs in a line-abreast formation gliding from the
/// world's start to its goal on a gently weaving path at `speed`, with planned polylines
/// (next 3 s), trails (last 6 s), FOV triangles sweeping their yaw and a HUD. Not a simulation:
/// no physics, no avoidance.
struct DemoFlightParams {
  int num_uavs = 4;             ///< >= 1.
  double speed = 1.8;           ///< Formation speed along x, m/s, > 0.
  double spacing = 1.6;         ///< Lateral spacing, m, > 0.
  double horizontal_fov = 1.5;  ///< FOV triangles' horizontal field of view, rad, (0, pi).
  double vertical_fov = 1.0;    ///< FOV frusta's vertical field of view, rad, [0, pi).
  double fov_range = 5.0;       ///< m, > 0.
  double rotor_speed = 1100.0;  ///< rad/s.
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// The demo flight's frame at time t (s, >= 0) over `generated`'s world.
SceneFrame MakeDemoFrame(const world_gen::GeneratedWorld& generated, const DemoFlightParams& params,
                         double t);

}  // namespace canopy::render
