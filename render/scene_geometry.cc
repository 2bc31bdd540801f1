#include "render/scene_geometry.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::render {

void SceneStyle::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("SceneStyle::Validate: " + field + " = " + std::to_string(value) +
                                " is out of range");
  };
  if (!(uav_scale > 0.0)) fail("uav_scale", uav_scale);
  if (!(arm_length > 0.0)) fail("arm_length", arm_length);
  if (!(rotor_radius > 0.0)) fail("rotor_radius", rotor_radius);
  if (!(gmm_sigma > 0.0)) fail("gmm_sigma", gmm_sigma);
  if (!(fov_alpha >= 0.0 && fov_alpha <= 1.0)) fail("fov_alpha", fov_alpha);
  if (!std::isfinite(ground_offset)) fail("ground_offset", ground_offset);
  for (int i = 0; i < 3; ++i) {
    if (!(tree_colour[i] >= 0.0 && tree_colour[i] <= 1.0)) fail("tree_colour", tree_colour[i]);
    if (!(wall_colour[i] >= 0.0 && wall_colour[i] <= 1.0)) fail("wall_colour", wall_colour[i]);
  }
}

MeshInstance MakeInstance(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& scale,
                          const Eigen::Vector4d& colour) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = X_WO.linear() * scale.asDiagonal();
  m.topRightCorner<3, 1>() = X_WO.translation();
  MeshInstance instance;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) instance.model[4 * c + r] = static_cast<float>(m(r, c));
  }
  for (int i = 0; i < 4; ++i) instance.colour[i] = static_cast<float>(colour[i]);
  return instance;
}

namespace {

Eigen::Vector4d WithAlpha(const Eigen::Vector3d& rgb, double alpha) {
  return Eigen::Vector4d(rgb.x(), rgb.y(), rgb.z(), alpha);
}

ColouredVertex Vertex(const Eigen::Vector3d& p, const Eigen::Vector4d& c) {
  ColouredVertex v;
  for (int i = 0; i < 3; ++i) v.position[i] = static_cast<float>(p[i]);
  for (int i = 0; i < 4; ++i) v.colour[i] = static_cast<float>(c[i]);
  return v;
}

void AddStrip(FrameGeometry* g, const std::vector<Eigen::Vector3d>& points,
              const Eigen::Vector4d& colour) {
  if (points.size() < 2) return;
  LineStrip strip;
  strip.first = static_cast<int>(g->line_vertices.size());
  strip.count = static_cast<int>(points.size());
  for (const Eigen::Vector3d& p : points) g->line_vertices.push_back(Vertex(p, colour));
  g->line_strips.push_back(strip);
}

Eigen::Isometry3d Translation(const Eigen::Vector3d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p;
  return X;
}

void AddQuadrotor(const UavPose& uav, double t, const SceneStyle& style, FrameGeometry* g) {
  const double s = style.uav_scale;
  const double arm = style.arm_length * s;
  const Eigen::Vector3d colour =
      uav.crashed ? Eigen::Vector3d(0.25, 0.25, 0.25) : UavColour(uav.colour_index);
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.linear() = uav.q_WB.normalized().toRotationMatrix();
  X_WB.translation() = uav.p_W;
  // Body, with a lighter nose marker along +x_B so heading is visible.
  g->boxes.push_back(MakeInstance(X_WB, Eigen::Vector3d(0.07, 0.05, 0.025) * s,
                                  WithAlpha(colour, 1.0)));
  g->boxes.push_back(MakeInstance(X_WB * Translation(Eigen::Vector3d(0.08 * s, 0, 0)),
                                  Eigen::Vector3d(0.02, 0.02, 0.02) * s,
                                  Eigen::Vector4d(0.95, 0.95, 0.95, 1.0)));
  for (int i = 0; i < 4; ++i) {
    // X configuration: rotors at 45 + 90 i degrees.
    const double a = std::numbers::pi / 4.0 + i * std::numbers::pi / 2.0;
    const Eigen::Vector3d dir(std::cos(a), std::sin(a), 0.0);
    Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
    X_BA.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_BA.translation() = 0.5 * arm * dir;
    g->boxes.push_back(MakeInstance(X_WB * X_BA, Eigen::Vector3d(0.5 * arm, 0.008 * s, 0.008 * s),
                                    Eigen::Vector4d(0.15, 0.15, 0.15, 1.0)));
    const Eigen::Vector3d rotor_B = arm * dir + Eigen::Vector3d(0, 0, 0.02 * s);
    // Blade angle from the rotor speed; alternate rotors spin the other way.
    const double spin = (i % 2 == 0 ? 1.0 : -1.0) * uav.rotor_speeds[i] * t + i;
    Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();
    X_BP.linear() = Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_BP.translation() = rotor_B;
    g->boxes.push_back(MakeInstance(X_WB * X_BP,
                                    Eigen::Vector3d(style.rotor_radius * s, 0.012 * s, 0.002 * s),
                                    Eigen::Vector4d(0.1, 0.1, 0.1, 1.0)));
    g->rotor_discs.push_back(
        MakeInstance(X_WB * Translation(rotor_B),
                     Eigen::Vector3d(style.rotor_radius * s, style.rotor_radius * s, 0.004 * s),
                     WithAlpha(colour, 0.35)));
  }
}

void AddFov(const FovTriangle& fov, double ground_z, const SceneStyle& style, FrameGeometry* g) {
  const Eigen::Vector3d colour = UavColour(fov.agent);
  const Eigen::Vector4d face = WithAlpha(colour, style.fov_alpha);
  const Eigen::Vector4d edge = WithAlpha(0.6 * colour, 1.0);
  const double z = ground_z + style.ground_offset;
  auto on_ground = [z](Eigen::Vector3d p) {
    p.z() = z;
    return p;
  };
  g->fov_ground.push_back(Vertex(on_ground(fov.apex_W), face));
  g->fov_ground.push_back(Vertex(on_ground(fov.far_left_W), face));
  g->fov_ground.push_back(Vertex(on_ground(fov.far_right_W), face));
  const Eigen::Vector3d up(0, 0, std::max(fov.far_half_height, 0.0));
  if (fov.far_half_height > 0.0) {
    const Eigen::Vector3d corners[4] = {fov.far_left_W + up, fov.far_right_W + up,
                                        fov.far_right_W - up, fov.far_left_W - up};
    for (int i = 0; i < 4; ++i) {
      g->frusta.push_back(Vertex(fov.apex_W, face));
      g->frusta.push_back(Vertex(corners[i], face));
      g->frusta.push_back(Vertex(corners[(i + 1) % 4], face));
      AddStrip(g, {fov.apex_W, corners[i]}, edge);
    }
    AddStrip(g, {corners[0], corners[1], corners[2], corners[3], corners[0]}, edge);
  } else {
    g->frusta.push_back(Vertex(fov.apex_W, face));
    g->frusta.push_back(Vertex(fov.far_left_W, face));
    g->frusta.push_back(Vertex(fov.far_right_W, face));
    AddStrip(g, {fov.apex_W, fov.far_left_W, fov.far_right_W, fov.apex_W}, edge);
  }
}

}  // namespace

WorldInstances BuildWorldInstances(const world_gen::WorldDescription& world,
                                   const SceneStyle& style) {
  style.Validate();
  WorldInstances out;
  for (const world_gen::Cylinder& c : world.cylinders) {
    // Bark shade varies with the id so neighbouring trunks stay distinguishable.
    const double shade = 0.9 + 0.1 * std::sin(1.7 * c.id);
    out.cylinders.push_back(MakeInstance(
        Translation(Eigen::Vector3d(c.center_W.x(), c.center_W.y(), world.ground_z)),
        Eigen::Vector3d(c.radius, c.radius, c.height),
        WithAlpha(shade * style.tree_colour, 1.0)));
  }
  for (const world_gen::Box& b : world.boxes) {
    Eigen::Isometry3d X_WO = Translation(b.center_W);
    X_WO.linear() = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    out.boxes.push_back(MakeInstance(X_WO, b.half_extents, WithAlpha(style.wall_colour, 1.0)));
  }
  return out;
}

FrameGeometry BuildFrameGeometry(const SceneFrame& frame, double ground_z,
                                 const SceneStyle& style) {
  style.Validate();
  FrameGeometry g;
  for (const UavPose& uav : frame.uavs) AddQuadrotor(uav, frame.t, style, &g);
  for (size_t i = 0; i < frame.trails.size(); ++i) {
    const int colour = i < frame.uavs.size() ? frame.uavs[i].colour_index : static_cast<int>(i);
    AddStrip(&g, frame.trails[i], WithAlpha(0.55 * UavColour(colour), 1.0));
  }
  for (size_t i = 0; i < frame.planned.size(); ++i) {
    const int colour = i < frame.uavs.size() ? frame.uavs[i].colour_index : static_cast<int>(i);
    const Eigen::Vector3d light = 0.5 * UavColour(colour) + Eigen::Vector3d::Constant(0.5);
    AddStrip(&g, frame.planned[i], WithAlpha(light, 1.0));
  }
  for (const FovTriangle& fov : frame.fovs) AddFov(fov, ground_z, style, &g);
  for (const Ellipsoid& e : frame.gmm) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(
        0.5 * (e.covariance + e.covariance.transpose()));
    CANOPY_REQUIRE(solver.info() == Eigen::Success, "ellipsoid covariance is not decomposable");
    Eigen::Isometry3d X_WE = Translation(e.mean_W);
    Eigen::Matrix3d axes = solver.eigenvectors();
    if (axes.determinant() < 0.0) axes.col(2) *= -1.0;
    X_WE.linear() = axes;
    const Eigen::Vector3d radii =
        style.gmm_sigma * solver.eigenvalues().cwiseMax(1e-8).cwiseSqrt();
    g.ellipsoids.push_back(MakeInstance(X_WE, radii, WithAlpha(UavColour(e.agent), 0.25)));
  }
  if (frame.goal_W) {
    g.spheres.push_back(MakeInstance(Translation(*frame.goal_W), Eigen::Vector3d::Constant(0.35),
                                     Eigen::Vector4d(0.1, 0.85, 0.3, 1.0)));
    Eigen::Vector3d foot = *frame.goal_W;
    foot.z() = ground_z;
    AddStrip(&g, {foot, *frame.goal_W}, Eigen::Vector4d(0.3, 0.3, 0.3, 1.0));
  }
  return g;
}

}  // namespace canopy::render
