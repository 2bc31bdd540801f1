#include "render/mesh.h"

#include <cmath>
#include <numbers>

#include "common/check.h"

namespace canopy::render {
namespace {

std::uint32_t AddVertex(Mesh* mesh, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  mesh->positions.push_back(p);
  mesh->normals.push_back(n);
  return static_cast<std::uint32_t>(mesh->positions.size() - 1);
}

void AddTriangle(Mesh* mesh, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  mesh->indices.insert(mesh->indices.end(), {a, b, c});
}

Eigen::Vector3f Ring(int i, int segments) {
  const double a = 2.0 * std::numbers::pi * i / segments;
  return Eigen::Vector3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f);
}

}  // namespace

Mesh MakeCylinderMesh(int segments, bool bottom_cap) {
  CANOPY_REQUIRE(segments >= 3, "segments = " << segments << " must be >= 3");
  Mesh mesh;
  const Eigen::Vector3f up(0, 0, 1);
  const Eigen::Vector3f down(0, 0, -1);
  // Side: a bottom and a top ring with radial normals.
  const std::uint32_t side = static_cast<std::uint32_t>(mesh.positions.size());
  for (int i = 0; i < segments; ++i) {
    const Eigen::Vector3f n = Ring(i, segments);
    AddVertex(&mesh, n, n);
    AddVertex(&mesh, n + up, n);
  }
  for (int i = 0; i < segments; ++i) {
    const std::uint32_t b0 = side + 2 * i;
    const std::uint32_t t0 = b0 + 1;
    const std::uint32_t b1 = side + 2 * ((i + 1) % segments);
    const std::uint32_t t1 = b1 + 1;
    AddTriangle(&mesh, b0, b1, t1);
    AddTriangle(&mesh, b0, t1, t0);
  }
  // Caps: a fan around the centre with axial normals.
  const std::uint32_t top_centre = AddVertex(&mesh, up, up);
  for (int i = 0; i < segments; ++i) AddVertex(&mesh, Ring(i, segments) + up, up);
  for (int i = 0; i < segments; ++i) {
    AddTriangle(&mesh, top_centre, top_centre + 1 + i, top_centre + 1 + (i + 1) % segments);
  }
  if (bottom_cap) {
    const std::uint32_t bottom_centre = AddVertex(&mesh, Eigen::Vector3f::Zero(), down);
    for (int i = 0; i < segments; ++i) AddVertex(&mesh, Ring(i, segments), down);
    for (int i = 0; i < segments; ++i) {
      AddTriangle(&mesh, bottom_centre, bottom_centre + 1 + (i + 1) % segments,
                  bottom_centre + 1 + i);
    }
  }
  return mesh;
}

Mesh MakeBoxMesh() {
  Mesh mesh;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      // Two tangents u, v with u x v = n.
      Eigen::Vector3f u = Eigen::Vector3f::Zero();
      u[(axis + 1) % 3] = 1.0f;
      const Eigen::Vector3f v = n.cross(u);
      const std::uint32_t c00 = AddVertex(&mesh, n - u - v, n);
      const std::uint32_t c10 = AddVertex(&mesh, n + u - v, n);
      const std::uint32_t c11 = AddVertex(&mesh, n + u + v, n);
      const std::uint32_t c01 = AddVertex(&mesh, n - u + v, n);
      AddTriangle(&mesh, c00, c10, c11);
      AddTriangle(&mesh, c00, c11, c01);
    }
  }
  return mesh;
}

Mesh MakeSphereMesh(int stacks, int slices) {
  CANOPY_REQUIRE(stacks >= 2 && slices >= 3,
                 "stacks = " << stacks << ", slices = " << slices << " must be >= 2, >= 3");
  Mesh mesh;
  // (stacks + 1) x (slices + 1) grid; the seam column is duplicated, the poles are degenerate
  // rows whose zero-area triangles are skipped.
  for (int i = 0; i <= stacks; ++i) {
    const double theta = std::numbers::pi * i / stacks;  // From +z.
    for (int j = 0; j <= slices; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / slices;
      const Eigen::Vector3f p(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      AddVertex(&mesh, p, p);
    }
  }
  auto index = [slices](int i, int j) { return static_cast<std::uint32_t>(i * (slices + 1) + j); };
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      if (i > 0) AddTriangle(&mesh, index(i, j), index(i + 1, j), index(i, j + 1));
      if (i < stacks - 1) AddTriangle(&mesh, index(i, j + 1), index(i + 1, j), index(i + 1, j + 1));
    }
  }
  return mesh;
}

}  // namespace canopy::render
