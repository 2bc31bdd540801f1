#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace canopy::render {

/// A triangle list with per-vertex normals (object frame), as the renderer uploads it.
struct Mesh {
  std::vector<Eigen::Vector3f> positions;  ///< 3 per triangle, counter-clockwise seen from outside.
  std::vector<Eigen::Vector3f> normals;    ///< Unit, one per position.
  int num_triangles() const { return static_cast<int>(positions.size() / 3); }
};

/// Closed cylinder of radius 1 around z, z in [0, 1], `segments` >= 3 sides.
Mesh MakeCylinderMesh(int segments);
/// Cube [-1, 1]^3 (half extents 1).
Mesh MakeBoxMesh();
/// Unit sphere from a `stacks` x `slices` latitude-longitude grid (>= 2, >= 3).
Mesh MakeSphereMesh(int stacks, int slices);

}  // namespace canopy::render
