#include "render/mesh.h"

#include <cmath>
#include <numbers>

#include "common/check.h"

namespace canopy::render {
namespace {

void AddTriangle(Mesh* mesh, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                 const Eigen::Vector3f& c, const Eigen::Vector3f& na, const Eigen::Vector3f& nb,
                 const Eigen::Vector3f& nc) {
  mesh->positions.insert(mesh->positions.end(), {a, b, c});
  mesh->normals.insert(mesh->normals.end(), {na, nb, nc});
}

}  // namespace

Mesh MakeCylinderMesh(int segments) {
  CANOPY_REQUIRE(segments >= 3, "segments = " << segments << " must be >= 3");
  Mesh mesh;
  const Eigen::Vector3f up(0, 0, 1);
  const Eigen::Vector3f down(0, 0, -1);
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2.0 * std::numbers::pi * i / segments;
    const double a1 = 2.0 * std::numbers::pi * (i + 1) / segments;
    const Eigen::Vector3f n0(static_cast<float>(std::cos(a0)), static_cast<float>(std::sin(a0)), 0);
    const Eigen::Vector3f n1(static_cast<float>(std::cos(a1)), static_cast<float>(std::sin(a1)), 0);
    const Eigen::Vector3f b0 = n0;
    const Eigen::Vector3f b1 = n1;
    const Eigen::Vector3f t0 = n0 + up;
    const Eigen::Vector3f t1 = n1 + up;
    AddTriangle(&mesh, b0, b1, t1, n0, n1, n1);
    AddTriangle(&mesh, b0, t1, t0, n0, n1, n0);
    AddTriangle(&mesh, up, t0, t1, up, up, up);
    AddTriangle(&mesh, Eigen::Vector3f::Zero(), b1, b0, down, down, down);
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
      Eigen::Vector3f v = n.cross(u);
      const Eigen::Vector3f c00 = n - u - v;
      const Eigen::Vector3f c10 = n + u - v;
      const Eigen::Vector3f c11 = n + u + v;
      const Eigen::Vector3f c01 = n - u + v;
      AddTriangle(&mesh, c00, c10, c11, n, n, n);
      AddTriangle(&mesh, c00, c11, c01, n, n, n);
    }
  }
  return mesh;
}

Mesh MakeSphereMesh(int stacks, int slices) {
  CANOPY_REQUIRE(stacks >= 2 && slices >= 3,
                 "stacks = " << stacks << ", slices = " << slices << " must be >= 2, >= 3");
  Mesh mesh;
  auto point = [&](int i, int j) {
    const double theta = std::numbers::pi * i / stacks;  // From +z.
    const double phi = 2.0 * std::numbers::pi * j / slices;
    return Eigen::Vector3f(static_cast<float>(std::sin(theta) * std::cos(phi)),
                           static_cast<float>(std::sin(theta) * std::sin(phi)),
                           static_cast<float>(std::cos(theta)));
  };
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const Eigen::Vector3f a = point(i, j);
      const Eigen::Vector3f b = point(i + 1, j);
      const Eigen::Vector3f c = point(i + 1, j + 1);
      const Eigen::Vector3f d = point(i, j + 1);
      if (i > 0) AddTriangle(&mesh, a, b, d, a, b, d);
      if (i < stacks - 1) AddTriangle(&mesh, d, b, c, d, b, c);
    }
  }
  return mesh;
}

}  // namespace canopy::render
