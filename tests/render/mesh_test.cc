#include "render/mesh.h"

#include <gtest/gtest.h>

namespace canopy::render {
namespace {

// Every triangle faces away from `centre` (outward, counter-clockwise seen from outside), the
// normals are unit and every index is valid.
void ExpectClosedOutward(const Mesh& mesh, const Eigen::Vector3f& centre) {
  ASSERT_EQ(mesh.positions.size(), mesh.normals.size());
  ASSERT_EQ(mesh.indices.size() % 3, 0u);
  for (const Eigen::Vector3f& n : mesh.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
  for (std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.positions.size());
  for (size_t t = 0; t < mesh.indices.size(); t += 3) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[t + 2]];
    const Eigen::Vector3f face = (b - a).cross(c - a);
    EXPECT_GT(face.norm(), 0.0f);
    EXPECT_GT(face.dot((a + b + c) / 3.0f - centre), 0.0f) << "triangle " << t / 3;
    // Vertex normals agree with the face orientation.
    EXPECT_GT(face.dot(mesh.normals[mesh.indices[t]]), 0.0f);
  }
}

TEST(MeshTest, CylinderIsClosedOutwardWithUnitRadius) {
  const Mesh mesh = MakeCylinderMesh(12);
  ExpectClosedOutward(mesh, Eigen::Vector3f(0, 0, 0.5f));
  EXPECT_EQ(mesh.num_triangles(), 4 * 12);
  for (const Eigen::Vector3f& p : mesh.positions) {
    EXPECT_LE(p.head<2>().norm(), 1.0f + 1e-6f);
    EXPECT_TRUE(p.z() == 0.0f || p.z() == 1.0f);
  }
  EXPECT_EQ(MakeCylinderMesh(12, false).num_triangles(), 3 * 12);
  EXPECT_THROW(MakeCylinderMesh(2), std::invalid_argument);
}

TEST(MeshTest, BoxIsTheUnitCube) {
  const Mesh mesh = MakeBoxMesh();
  ExpectClosedOutward(mesh, Eigen::Vector3f::Zero());
  EXPECT_EQ(mesh.num_triangles(), 12);
  for (const Eigen::Vector3f& p : mesh.positions) EXPECT_FLOAT_EQ(p.cwiseAbs().maxCoeff(), 1.0f);
}

TEST(MeshTest, SphereVerticesLieOnTheUnitSphere) {
  const Mesh mesh = MakeSphereMesh(6, 8);
  ExpectClosedOutward(mesh, Eigen::Vector3f::Zero());
  EXPECT_EQ(mesh.num_triangles(), 2 * 8 * (6 - 1));
  for (const Eigen::Vector3f& p : mesh.positions) EXPECT_NEAR(p.norm(), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace canopy::render
