#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace canopy::render {

/// An indexed triangle mesh with per-vertex normals (object frame), as the renderer uploads it.
/// Vertices are shared between triangles wherever the normal is continuous (fewer vertex-shader
/// runs, which is what limits a software rasteriser such as llvmpipe).
struct Mesh {
  std::vector<Eigen::Vector3f> positions;  ///< One per vertex.
  std::vector<Eigen::Vector3f> normals;    ///< Unit, one per vertex.
  std::vector<std::uint32_t> indices;      ///< 3 per triangle, counter-clockwise from outside.
  int num_triangles() const { return static_cast<int>(indices.size() / 3); }
};

/// Cylinder of radius 1 around z, z in [0, 1], `segments` >= 3 sides, with a top cap and, when
/// `bottom_cap`, a bottom cap (trunks stand on the ground and need none).
Mesh MakeCylinderMesh(int segments, bool bottom_cap = true);
/// Cube [-1, 1]^3 (half extents 1).
Mesh MakeBoxMesh();
/// Unit sphere from a `stacks` x `slices` latitude-longitude grid (>= 2, >= 3).
Mesh MakeSphereMesh(int stacks, int slices);

}  // namespace canopy::render
