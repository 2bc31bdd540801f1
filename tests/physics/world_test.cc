#include "physics/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <string>

#include "world_gen/generators.h"

namespace canopy::physics {
namespace {

world_gen::WorldDescription EmptyWorld() { return world_gen::GenerateEmpty({}).world; }

RigidBodyParams Disc() {
  RigidBodyParams p;
  p.mass = 0.98;
  p.inertia_B = Eigen::Vector3d(2.64e-3, 2.64e-3, 4.96e-3);
  p.collision_radius = 0.3;
  p.collision_height = 0.1;
  return p;
}

BodyState At(const Eigen::Vector3d& p_W) {
  BodyState s;
  s.p_W = p_W;
  return s;
}

void ExpectThrowsNaming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected one naming " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(WorldConfigTest, RejectsBadFieldsNamingThem) {
  WorldConfig c;
  c.time_step = -1e-3;
  ExpectThrowsNaming([&] { c.Validate(); }, "time_step");
  c = WorldConfig{};
  c.gravity_W.x() = std::nan("");
  ExpectThrowsNaming([&] { c.Validate(); }, "gravity_W");
  ExpectThrowsNaming([&] { World(EmptyWorld(), WorldConfig{0.0}); }, "time_step");
}

TEST(RigidBodyParamsTest, RejectsBadFieldsNamingThem) {
  RigidBodyParams p = Disc();
  p.mass = -1.0;
  ExpectThrowsNaming([&] { p.Validate(); }, "mass");
  p = Disc();
  p.inertia_B.y() = 0.0;
  ExpectThrowsNaming([&] { p.Validate(); }, "inertia_B[1]");
  p = Disc();
  p.collision_radius = 0.0;
  ExpectThrowsNaming([&] { p.Validate(); }, "collision_radius");
  World world(EmptyWorld());
  p = Disc();
  p.collision_height = -0.1;
  ExpectThrowsNaming([&] { world.AddBody(p, At({0, 0, 1})); }, "collision_height");
  ExpectThrowsNaming([&] { world.GetBodyState(0); }, "body 0");
}

TEST(WorldTest, FreeFallMatchesHalfGTSquared) {
  World world(EmptyWorld());
  const double z0 = 20.0;
  const int body = world.AddBody(Disc(), At({1.0, 2.0, z0}));
  const double g = 9.81;
  const double dt = world.time_step();
  for (int n = 1; n <= 1000; ++n) {
    world.Step();
    const BodyState s = world.GetBodyState(body);
    const double t = world.time();
    ASSERT_NEAR(t, n * dt, 1e-12);
    // Velocity is exact; position of the semi-implicit Euler scheme is g dt^2 n (n + 1) / 2,
    // which is g t^2 / 2 plus the scheme's O(dt) term g t dt / 2.
    EXPECT_NEAR(s.v_W.z(), -g * t, 1e-9);
    EXPECT_NEAR(s.p_W.z(), z0 - 0.5 * g * t * t, 0.5 * g * t * dt + 1e-9);
    EXPECT_NEAR(s.p_W.z(), z0 - 0.5 * g * dt * dt * n * (n + 1), 1e-9);
    EXPECT_NEAR(s.p_W.x(), 1.0, 1e-12);
    EXPECT_NEAR(s.p_W.y(), 2.0, 1e-12);
  }
  EXPECT_TRUE(world.contacts().empty());
}

TEST(WorldTest, ForceAtPointGivesLinearAndAngularImpulse) {
  WorldConfig config;
  config.gravity_W.setZero();
  World world(EmptyWorld(), config);
  const RigidBodyParams p = Disc();
  const Eigen::Vector3d p0(0.0, 0.0, 2.0);
  const int body = world.AddBody(p, At(p0));
  const Eigen::Vector3d f_W(0.0, 0.0, 1.5);
  const Eigen::Vector3d r_W(0.1, 0.2, 0.0);
  world.ApplyForceAtPoint(body, f_W, p0 + r_W);
  world.Step();
  const BodyState s = world.GetBodyState(body);
  const double dt = world.time_step();
  const Eigen::Vector3d tau = r_W.cross(f_W);  // (0.3, -0.15, 0)
  EXPECT_NEAR((s.v_W - f_W / p.mass * dt).norm(), 0.0, 1e-12);
  const Eigen::Vector3d w_expected = tau.cwiseQuotient(p.inertia_B) * dt;
  EXPECT_NEAR((s.w_B - w_expected).norm(), 0.0, 1e-6 * w_expected.norm());
  // Forces are cleared by Step: the next step keeps the velocities.
  world.Step();
  const BodyState s2 = world.GetBodyState(body);
  EXPECT_NEAR((s2.v_W - s.v_W).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s2.w_B - s.w_B).norm(), 0.0, 1e-6 * w_expected.norm());
}

TEST(WorldTest, TorqueSpinsUpAboutZ) {
  WorldConfig config;
  config.gravity_W.setZero();
  World world(EmptyWorld(), config);
  const RigidBodyParams p = Disc();
  const int body = world.AddBody(p, At({0, 0, 2}));
  for (int i = 0; i < 100; ++i) {
    world.ApplyTorque(body, Eigen::Vector3d(0, 0, 1e-3));
    world.Step();
  }
  // Pure spin about a principal axis: w_z = tau t / Izz, no coupling.
  const BodyState s = world.GetBodyState(body);
  EXPECT_NEAR(s.w_B.z(), 1e-3 * 0.1 / p.inertia_B.z(), 1e-9);
  EXPECT_NEAR(s.w_B.head<2>().norm(), 0.0, 1e-12);
  const double yaw = 2.0 * std::atan2(s.q_WB.z(), s.q_WB.w());
  EXPECT_NEAR(yaw, 0.5 * 1e-3 / p.inertia_B.z() * 0.1 * 0.1, 2e-3);
}

TEST(WorldTest, FlyingIntoATreeGivesAContactWithItsId) {
  world_gen::WorldDescription desc = EmptyWorld();
  world_gen::Cylinder tree;
  tree.id = 7;
  tree.center_W = Eigen::Vector2d(2.0, 0.0);
  tree.radius = 0.3;
  tree.height = 4.0;
  desc.cylinders.push_back(tree);
  WorldConfig config;
  config.gravity_W.setZero();
  World world(desc, config);
  BodyState s0 = At({0.0, 0.0, 1.0});
  s0.v_W = Eigen::Vector3d(2.0, 0.0, 0.0);
  const int body = world.AddBody(Disc(), s0);
  bool found = false;
  double t_contact = 0.0;
  for (int i = 0; i < 1500 && !found; ++i) {
    world.Step();
    for (const ContactEvent& e : world.contacts()) {
      EXPECT_EQ(e.body, body);
      EXPECT_EQ(e.other_body, -1);
      EXPECT_EQ(e.obstacle_id, 7);
      if (e.impulse > 0.0) {
        found = true;
        t_contact = e.t;
        EXPECT_NEAR(e.p_W.x(), 2.0 - 0.3, 0.02);
        EXPECT_NEAR(e.p_W.y(), 0.0, 0.02);
      }
    }
  }
  ASSERT_TRUE(found);
  // Surfaces meet when the centre is at 2 - 0.3 - 0.3 = 1.4 m, i.e. after 0.7 s at 2 m/s.
  EXPECT_NEAR(t_contact, 0.7, 0.02);
  EXPECT_LT(world.GetBodyState(body).v_W.x(), 1.0);  // the trunk stopped it
}

TEST(WorldTest, RestingOnGroundAndBodyBodyContacts) {
  World world(EmptyWorld());
  const int a = world.AddBody(Disc(), At({0.0, 0.0, 0.2}));
  BodyState sb = At({5.0, 0.0, 2.0});
  sb.v_W = Eigen::Vector3d(-1.0, 0.0, 0.0);
  BodyState sc = At({3.0, 0.0, 2.0});
  const int b = world.AddBody(Disc(), sb);
  const int c = world.AddBody(Disc(), sc);
  bool ground = false;
  bool pair = false;
  for (int i = 0; i < 2000; ++i) {
    // Hold b and c up against gravity so that only their mutual contact happens.
    world.ApplyForceAtPoint(b, Eigen::Vector3d(0, 0, 0.98 * 9.81), world.GetBodyState(b).p_W);
    world.ApplyForceAtPoint(c, Eigen::Vector3d(0, 0, 0.98 * 9.81), world.GetBodyState(c).p_W);
    world.Step();
    for (const ContactEvent& e : world.contacts()) {
      if (e.body == a && e.obstacle_id == world_gen::kGroundId) ground = true;
      if (e.body == b && e.other_body == c && e.obstacle_id == -1) pair = true;
    }
  }
  EXPECT_TRUE(ground);
  EXPECT_TRUE(pair);
  // The body at rest lies on the ground: centre at half its height.
  EXPECT_NEAR(world.GetBodyState(a).p_W.z(), 0.05, 0.01);
}

TEST(WorldTest, SetBodyStateRoundTrips) {
  World world(EmptyWorld());
  const int body = world.AddBody(Disc(), At({0, 0, 1}));
  BodyState s;
  s.p_W = Eigen::Vector3d(1, 2, 3);
  s.v_W = Eigen::Vector3d(0.1, -0.2, 0.3);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  s.w_B = Eigen::Vector3d(0.5, -0.6, 0.7);
  world.SetBodyState(body, s);
  const BodyState r = world.GetBodyState(body);
  EXPECT_NEAR((r.p_W - s.p_W).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.v_W - s.v_W).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.q_WB.angularDistance(s.q_WB), 0.0, 1e-9);
  EXPECT_NEAR((r.w_B - s.w_B).norm(), 0.0, 1e-12);
  EXPECT_TRUE(IsFinite(r));
  BodyState bad = r;
  bad.w_B.y() = std::nan("");
  EXPECT_FALSE(IsFinite(bad));
  s.q_WB.coeffs() *= 2.0;
  ExpectThrowsNaming([&] { world.SetBodyState(body, s); }, "q_WB");
}

TEST(WorldTest, SameInputsGiveBitIdenticalStates) {
  const world_gen::WorldDescription desc = world_gen::GenerateForest({}, 3).world;
  auto run = [&] {
    World world(desc);
    std::vector<BodyState> out;
    for (int k = 0; k < 4; ++k) {
      BodyState s = At({-20.0 + 0.7 * k, 0.5 * k, 1.0 + 0.1 * k});
      s.v_W = Eigen::Vector3d(3.0, 0.2 * k, 0.0);
      world.AddBody(Disc(), s);
    }
    for (int i = 0; i < 3000; ++i) {
      for (int k = 0; k < 4; ++k) {
        const BodyState s = world.GetBodyState(k);
        world.ApplyForceAtPoint(k, Eigen::Vector3d(0.01 * k, 0, 9.7),
                                s.p_W + Eigen::Vector3d(0.05, 0, 0));
      }
      world.Step();
    }
    for (int k = 0; k < 4; ++k) out.push_back(world.GetBodyState(k));
    return out;
  };
  const auto a = run();
  const auto b = run();
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(0, std::memcmp(a[k].p_W.data(), b[k].p_W.data(), sizeof(double) * 3));
    EXPECT_EQ(0, std::memcmp(a[k].v_W.data(), b[k].v_W.data(), sizeof(double) * 3));
    EXPECT_EQ(
        0, std::memcmp(a[k].q_WB.coeffs().data(), b[k].q_WB.coeffs().data(), sizeof(double) * 4));
    EXPECT_EQ(0, std::memcmp(a[k].w_B.data(), b[k].w_B.data(), sizeof(double) * 3));
  }
}

}  // namespace
}  // namespace canopy::physics
