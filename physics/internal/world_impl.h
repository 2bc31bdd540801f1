#pragma once

// Private to physics/*.cc: the Bullet objects behind World. Never include it from outside
// physics/ (Bullet types stay inside this folder).

#include <btBulletDynamicsCommon.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "physics/ray_primitives.h"
#include "physics/world.h"

namespace canopy::physics {
namespace internal {

// Kind of a collision object, stored in btCollisionObject::getUserIndex(); the index within its
// kind in getUserIndex2().
enum ObjectKind : int { kKindGround = 0, kKindCylinder = 1, kKindBox = 2, kKindBody = 3 };

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d ToEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btQuaternion ToBt(const Eigen::Quaterniond& q) {
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
inline Eigen::Quaterniond ToEigen(const btQuaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
}
inline Eigen::Matrix3d ToEigen(const btMatrix3x3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  }
  return r;
}

}  // namespace internal

struct World::Impl {
  world_gen::WorldDescription description;
  WorldConfig config;
  long long num_steps = 0;
  std::vector<ContactEvent> contacts;

  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> statics;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<RigidBodyParams> body_params;

  // Exact primitives for ray casting, indexed by getUserIndex2() within their kind.
  std::vector<ray::VerticalCylinder> ray_cylinders;
  std::vector<ray::OrientedBox> ray_boxes;

  ~Impl() {
    if (!world) return;
    for (auto& b : bodies) world->removeRigidBody(b.get());
    for (auto& s : statics) world->removeCollisionObject(s.get());
  }

  void AddStatic(btCollisionShape* shape, const btTransform& X_W, int kind, int index) {
    shapes.emplace_back(shape);
    auto obj = std::make_unique<btCollisionObject>();
    obj->setCollisionShape(shape);
    obj->setWorldTransform(X_W);
    obj->setUserIndex(kind);
    obj->setUserIndex2(index);
    obj->setFriction(0.5);
    // Inactive: btCollisionWorld::updateAabbs then skips it (its bounds never change); contacts
    // with active dynamic bodies are still found.
    obj->setActivationState(ISLAND_SLEEPING);
    world->addCollisionObject(obj.get(), btBroadphaseProxy::StaticFilter,
                              btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    statics.push_back(std::move(obj));
  }

  int ObstacleId(const btCollisionObject* obj) const {
    switch (obj->getUserIndex()) {
      case internal::kKindGround:
        return world_gen::kGroundId;
      case internal::kKindCylinder:
        return ray_cylinders[obj->getUserIndex2()].id;
      case internal::kKindBox:
        return ray_boxes[obj->getUserIndex2()].id;
      default:
        return BodyHitId(obj->getUserIndex2());
    }
  }

  ray::BodyCylinder BodyPrimitive(int b) const {
    const btTransform& X = bodies[b]->getWorldTransform();
    ray::BodyCylinder c;
    c.R_BW = internal::ToEigen(X.getBasis()).transpose();
    c.p_W = internal::ToEigen(X.getOrigin());
    c.r2 = body_params[b].collision_radius * body_params[b].collision_radius;
    c.half_height = 0.5 * body_params[b].collision_height;
    c.id = BodyHitId(b);
    c.order = ray::kBodyOrderBase + b;
    return c;
  }

  void CheckBody(const char* who, int body) const {
    if (body < 0 || body >= static_cast<int>(bodies.size())) {
      throw std::invalid_argument(std::string(who) + ": body " + std::to_string(body) +
                                  " out of range [0, " + std::to_string(bodies.size()) + ")");
    }
  }

  void CollectContacts();
  void CastChunk(std::span<const Eigen::Vector3d> o, std::span<const Eigen::Vector3d> d,
                 double max_range, std::span<RayHit> hits, int ignore_body) const;
  RayHit CastOneThroughTree(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                            int ignore_body) const;
};

}  // namespace canopy::physics
