#include "physics/world.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "common/check.h"
#include "physics/internal/world_impl.h"
#include "physics/ray_primitives.h"

namespace canopy::physics {
namespace {

using internal::kKindBody;
using internal::kKindBox;
using internal::kKindCylinder;
using internal::kKindGround;
using internal::ToBt;
using internal::ToEigen;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Collision margin of static shapes, m: small, so Bullet's rounded edges stay close to the
// exact geometry, yet well above the solver's numerical noise.
constexpr double kStaticMargin = 0.005;

std::string Str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void RequirePositive(const char* who, const char* field, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string(who) + ": " + field + " must be finite and > 0, got " +
                                Str(v));
  }
}

void CheckState(const char* who, const BodyState& s) {
  if (!s.p_W.allFinite() || !s.v_W.allFinite() || !s.w_B.allFinite() ||
      !s.q_WB.coeffs().allFinite() || std::abs(s.q_WB.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument(std::string(who) +
                                ": state must be finite with a unit quaternion q_WB");
  }
}

}  // namespace

void WorldConfig::Validate() const {
  RequirePositive("WorldConfig::Validate", "time_step", time_step);
  if (!gravity_W.allFinite()) {
    throw std::invalid_argument("WorldConfig::Validate: gravity_W must be finite");
  }
}

void RigidBodyParams::Validate() const {
  RequirePositive("RigidBodyParams::Validate", "mass", mass);
  for (int k = 0; k < 3; ++k) {
    const std::string field = "inertia_B[" + std::to_string(k) + "]";
    RequirePositive("RigidBodyParams::Validate", field.c_str(), inertia_B[k]);
  }
  RequirePositive("RigidBodyParams::Validate", "collision_radius", collision_radius);
  RequirePositive("RigidBodyParams::Validate", "collision_height", collision_height);
}

World::World(const world_gen::WorldDescription& world, const WorldConfig& config)
    : impl_(std::make_unique<Impl>()) {
  world_gen::Validate(world);
  config.Validate();
  Impl& m = *impl_;
  m.description = world;
  m.config = config;
  m.collision_config = std::make_unique<btDefaultCollisionConfiguration>();
  m.dispatcher = std::make_unique<btCollisionDispatcher>(m.collision_config.get());
  m.broadphase = std::make_unique<btDbvtBroadphase>();
  m.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  m.world = std::make_unique<btDiscreteDynamicsWorld>(m.dispatcher.get(), m.broadphase.get(),
                                                      m.solver.get(), m.collision_config.get());
  m.world->setGravity(ToBt(config.gravity_W));
  // Static AABBs never change: only active (dynamic) objects get their bounds updated.
  m.world->setForceUpdateAllAabbs(false);

  btTransform X_W;
  X_W.setIdentity();
  m.AddStatic(new btStaticPlaneShape(btVector3(0, 0, 1), world.ground_z), X_W, kKindGround, 0);
  for (const world_gen::Cylinder& c : world.cylinders) {
    auto* shape = new btCylinderShapeZ(btVector3(c.radius, c.radius, 0.5 * c.height));
    shape->setMargin(std::min(kStaticMargin, 0.5 * c.radius));
    X_W.setIdentity();
    X_W.setOrigin(btVector3(c.center_W.x(), c.center_W.y(), world.ground_z + 0.5 * c.height));
    const int index = static_cast<int>(m.ray_cylinders.size());
    m.ray_cylinders.push_back({c.center_W.x(), c.center_W.y(), c.radius * c.radius, world.ground_z,
                               world.ground_z + c.height, c.id, index});
    m.AddStatic(shape, X_W, kKindCylinder, index);
  }
  for (const world_gen::Box& b : world.boxes) {
    auto* shape = new btBoxShape(ToBt(b.half_extents));
    shape->setMargin(std::min(kStaticMargin, 0.5 * b.half_extents.minCoeff()));
    const Eigen::Matrix3d R_WL =
        Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_W.setIdentity();
    X_W.setOrigin(ToBt(b.center_W));
    X_W.setRotation(btQuaternion(btVector3(0, 0, 1), b.yaw));
    const int index = static_cast<int>(m.ray_boxes.size());
    m.ray_boxes.push_back({R_WL.transpose(), b.center_W, b.half_extents, b.id,
                           static_cast<int>(world.cylinders.size()) + index});
    m.AddStatic(shape, X_W, kKindBox, index);
  }
}

World::~World() = default;

int World::AddBody(const RigidBodyParams& params, const BodyState& initial) {
  params.Validate();
  CheckState("World::AddBody", initial);
  Impl& m = *impl_;
  auto* shape = new btCylinderShapeZ(
      btVector3(params.collision_radius, params.collision_radius, 0.5 * params.collision_height));
  shape->setMargin(std::min(0.01, 0.25 * params.collision_height));
  m.shapes.emplace_back(shape);
  btRigidBody::btRigidBodyConstructionInfo info(params.mass, nullptr, shape,
                                                ToBt(params.inertia_B));
  info.m_linearDamping = 0.0;
  info.m_angularDamping = 0.0;
  info.m_friction = 0.5;
  info.m_restitution = 0.0;
  auto body = std::make_unique<btRigidBody>(info);
  const int index = static_cast<int>(m.bodies.size());
  body->setUserIndex(kKindBody);
  body->setUserIndex2(index);
  body->setActivationState(DISABLE_DEACTIVATION);
  body->setSleepingThresholds(0.0, 0.0);
  m.world->addRigidBody(body.get());
  m.bodies.push_back(std::move(body));
  m.body_params.push_back(params);
  SetBodyState(index, initial);
  return index;
}

int World::num_bodies() const { return static_cast<int>(impl_->bodies.size()); }

const RigidBodyParams& World::body_params(int body) const {
  impl_->CheckBody("World::body_params", body);
  return impl_->body_params[body];
}

BodyState World::GetBodyState(int body) const {
  impl_->CheckBody("World::GetBodyState", body);
  const btRigidBody& b = *impl_->bodies[body];
  const btTransform& X = b.getWorldTransform();
  BodyState s;
  s.p_W = ToEigen(X.getOrigin());
  s.q_WB = ToEigen(X.getRotation());
  s.v_W = ToEigen(b.getLinearVelocity());
  s.w_B = s.q_WB.conjugate() * ToEigen(b.getAngularVelocity());
  return s;
}

void World::SetBodyState(int body, const BodyState& state) {
  impl_->CheckBody("World::SetBodyState", body);
  CheckState("World::SetBodyState", state);
  btRigidBody& b = *impl_->bodies[body];
  btTransform X;
  X.setOrigin(ToBt(state.p_W));
  X.setRotation(ToBt(state.q_WB.normalized()));
  b.setWorldTransform(X);
  b.setInterpolationWorldTransform(X);
  b.setLinearVelocity(ToBt(state.v_W));
  b.setAngularVelocity(ToBt(state.q_WB.normalized() * state.w_B));
  b.setInterpolationLinearVelocity(b.getLinearVelocity());
  b.setInterpolationAngularVelocity(b.getAngularVelocity());
  impl_->world->updateSingleAabb(&b);
}

void World::ApplyForceAtPoint(int body, const Eigen::Vector3d& f_W, const Eigen::Vector3d& p_W) {
  impl_->CheckBody("World::ApplyForceAtPoint", body);
  btRigidBody& b = *impl_->bodies[body];
  b.applyForce(ToBt(f_W), ToBt(p_W) - b.getCenterOfMassPosition());
}

void World::ApplyTorque(int body, const Eigen::Vector3d& tau_W) {
  impl_->CheckBody("World::ApplyTorque", body);
  impl_->bodies[body]->applyTorque(ToBt(tau_W));
}

void World::Step() {
  Impl& m = *impl_;
  // maxSubSteps = 0: exactly one internal step of time_step, no interpolation.
  m.world->stepSimulation(m.config.time_step, 0);
  ++m.num_steps;
  m.CollectContacts();
}

void World::Impl::CollectContacts() {
  contacts.clear();
  const double t = static_cast<double>(num_steps) * config.time_step;
  const int num_manifolds = dispatcher->getNumManifolds();
  for (int i = 0; i < num_manifolds; ++i) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(i);
    const auto* a = manifold->getBody0();
    const auto* b = manifold->getBody1();
    double impulse = 0.0;
    double deepest = kInf;
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
    bool touching = false;
    for (int k = 0; k < manifold->getNumContacts(); ++k) {
      const btManifoldPoint& pt = manifold->getContactPoint(k);
      if (pt.getDistance() > 0.0 && pt.getAppliedImpulse() <= 0.0) continue;
      touching = true;
      impulse += pt.getAppliedImpulse();
      if (pt.getDistance() < deepest) {
        deepest = pt.getDistance();
        p_W = 0.5 * (ToEigen(pt.getPositionWorldOnA()) + ToEigen(pt.getPositionWorldOnB()));
      }
    }
    if (!touching) continue;
    if (a->getUserIndex() != kKindBody) std::swap(a, b);
    CANOPY_CHECK(a->getUserIndex() == kKindBody);
    ContactEvent e;
    e.t = t;
    e.impulse = impulse;
    e.p_W = p_W;
    if (b->getUserIndex() == kKindBody) {
      e.body = std::min(a->getUserIndex2(), b->getUserIndex2());
      e.other_body = std::max(a->getUserIndex2(), b->getUserIndex2());
      e.obstacle_id = -1;
    } else {
      e.body = a->getUserIndex2();
      e.other_body = -1;
      e.obstacle_id = ObstacleId(b);
    }
    contacts.push_back(e);
  }
  // Manifold order follows Bullet's pair cache; sort so that the list reads the same way
  // whatever the internal order.
  std::sort(contacts.begin(), contacts.end(), [](const ContactEvent& x, const ContactEvent& y) {
    if (x.body != y.body) return x.body < y.body;
    if (x.other_body != y.other_body) return x.other_body < y.other_body;
    return x.obstacle_id < y.obstacle_id;
  });
}

double World::time() const {
  return static_cast<double>(impl_->num_steps) * impl_->config.time_step;
}
double World::time_step() const { return impl_->config.time_step; }
double World::ground_z() const { return impl_->description.ground_z; }
const world_gen::WorldDescription& World::description() const { return impl_->description; }
const std::vector<ContactEvent>& World::contacts() const { return impl_->contacts; }

}  // namespace canopy::physics
