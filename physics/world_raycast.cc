// World::CastRays (broadphase culling + exact primitives) and the btCollisionWorld::rayTest
// reference.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "physics/internal/world_impl.h"
#include "physics/ray_primitives.h"
#include "physics/world.h"

namespace canopy::physics {
namespace {

using internal::kKindBody;
using internal::kKindBox;
using internal::kKindCylinder;
using internal::kKindGround;
using internal::ToBt;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays per culling chunk, and the candidate count above which a chunk falls back to per-ray
// broadphase traversal (a chunk whose rays spread over much of the world).
constexpr std::size_t kChunkRays = 256;
constexpr std::size_t kMaxChunkCandidates = 48;

void CheckRayArgs(const char* who, std::size_t num_origins, std::size_t num_dirs,
                  std::size_t num_hits, double max_range) {
  if (num_origins != num_dirs || num_origins != num_hits) {
    throw std::invalid_argument(std::string(who) +
                                ": origins_W, directions_W and hits differ in size (" +
                                std::to_string(num_origins) + ", " + std::to_string(num_dirs) +
                                ", " + std::to_string(num_hits) + ")");
  }
  if (!(max_range > 0.0) || !std::isfinite(max_range)) {
    throw std::invalid_argument(std::string(who) + ": max_range must be finite and > 0, got " +
                                std::to_string(max_range));
  }
}

// Collects the collision objects whose broadphase AABB overlaps a query box.
struct AabbCollector : public btBroadphaseAabbCallback {
  std::vector<const btCollisionObject*>* objects = nullptr;
  bool process(const btBroadphaseProxy* proxy) override {
    objects->push_back(static_cast<const btCollisionObject*>(proxy->m_clientObject));
    return true;
  }
};

// Exact intersection of one ray with every object the broadphase tree's ray traversal reaches.
struct ExactRayCallback : public btBroadphaseRayCallback {
  const World::Impl* impl = nullptr;
  Eigen::Vector3d o, d;
  int ignore_body = -1;
  double best = kInf;
  int best_id = world_gen::kNoId;
  int best_order = 0;

  bool process(const btBroadphaseProxy* proxy) override {
    const auto* obj = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    const int index = obj->getUserIndex2();
    switch (obj->getUserIndex()) {
      case kKindGround:
        ray::KeepNearest(ray::IntersectGround(impl->description.ground_z, o, d),
                         world_gen::kGroundId, ray::kGroundOrder, &best, &best_id, &best_order);
        break;
      case kKindCylinder: {
        const ray::VerticalCylinder& c = impl->ray_cylinders[index];
        ray::KeepNearest(ray::Intersect(c, o, d), c.id, c.order, &best, &best_id, &best_order);
        break;
      }
      case kKindBox: {
        const ray::OrientedBox& b = impl->ray_boxes[index];
        ray::KeepNearest(ray::Intersect(b, o, d), b.id, b.order, &best, &best_id, &best_order);
        break;
      }
      default: {
        if (index == ignore_body) return true;
        const ray::BodyCylinder c = impl->BodyPrimitive(index);
        ray::KeepNearest(ray::Intersect(c, o, d), c.id, c.order, &best, &best_id, &best_order);
        break;
      }
    }
    return true;
  }
};

}  // namespace

RayHit World::Impl::CastOneThroughTree(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                       double max_range, int ignore_body) const {
  ExactRayCallback cb;
  cb.impl = this;
  cb.o = o;
  cb.d = d;
  cb.ignore_body = ignore_body;
  for (int k = 0; k < 3; ++k) {
    cb.m_rayDirectionInverse[k] = d[k] == 0.0 ? BT_LARGE_FLOAT : 1.0 / d[k];
  }
  cb.m_signs[0] = cb.m_rayDirectionInverse[0] < 0.0;
  cb.m_signs[1] = cb.m_rayDirectionInverse[1] < 0.0;
  cb.m_signs[2] = cb.m_rayDirectionInverse[2] < 0.0;
  cb.m_lambda_max = max_range;
  broadphase->rayTest(ToBt(o), ToBt(o + max_range * d), cb);
  if (!(cb.best <= max_range)) return RayHit{kInf, world_gen::kNoId};
  return RayHit{cb.best, cb.best_id};
}

void World::Impl::CastChunk(std::span<const Eigen::Vector3d> origins,
                            std::span<const Eigen::Vector3d> dirs, double max_range,
                            std::span<RayHit> hits, int ignore_body) const {
  // One AABB query for the chunk: the box around every ray segment.
  Eigen::Vector3d lo = origins[0].cwiseMin(origins[0] + max_range * dirs[0]);
  Eigen::Vector3d hi = origins[0].cwiseMax(origins[0] + max_range * dirs[0]);
  for (std::size_t i = 1; i < origins.size(); ++i) {
    const Eigen::Vector3d end = origins[i] + max_range * dirs[i];
    lo = lo.cwiseMin(origins[i]).cwiseMin(end);
    hi = hi.cwiseMax(origins[i]).cwiseMax(end);
  }
  std::vector<const btCollisionObject*> objects;
  objects.reserve(kMaxChunkCandidates + 8);
  AabbCollector collector;
  collector.objects = &objects;
  broadphase->aabbTest(ToBt(lo), ToBt(hi), collector);

  if (objects.size() > kMaxChunkCandidates) {
    for (std::size_t i = 0; i < origins.size(); ++i) {
      hits[i] = CastOneThroughTree(origins[i], dirs[i], max_range, ignore_body);
    }
    return;
  }
  // Candidate lists by kind: no dispatch per ray and primitive.
  bool ground = false;
  std::vector<ray::VerticalCylinder> cylinders;
  std::vector<ray::OrientedBox> boxes;
  std::vector<ray::BodyCylinder> discs;
  for (const btCollisionObject* obj : objects) {
    const int index = obj->getUserIndex2();
    switch (obj->getUserIndex()) {
      case kKindGround:
        ground = true;
        break;
      case kKindCylinder:
        cylinders.push_back(ray_cylinders[index]);
        break;
      case kKindBox:
        boxes.push_back(ray_boxes[index]);
        break;
      default:
        if (index != ignore_body) discs.push_back(BodyPrimitive(index));
        break;
    }
  }
  const double ground_z = description.ground_z;
  for (std::size_t i = 0; i < origins.size(); ++i) {
    const Eigen::Vector3d& o = origins[i];
    const Eigen::Vector3d& d = dirs[i];
    double best = kInf;
    int best_id = world_gen::kNoId;
    int best_order = 0;
    if (ground) {
      best = ray::IntersectGround(ground_z, o, d);
      if (best < kInf) {
        best_id = world_gen::kGroundId;
        best_order = ray::kGroundOrder;
      }
    }
    for (const ray::VerticalCylinder& c : cylinders) {
      ray::KeepNearest(ray::Intersect(c, o, d), c.id, c.order, &best, &best_id, &best_order);
    }
    for (const ray::OrientedBox& b : boxes) {
      ray::KeepNearest(ray::Intersect(b, o, d), b.id, b.order, &best, &best_id, &best_order);
    }
    for (const ray::BodyCylinder& c : discs) {
      ray::KeepNearest(ray::Intersect(c, o, d), c.id, c.order, &best, &best_id, &best_order);
    }
    hits[i] = best <= max_range ? RayHit{best, best_id} : RayHit{kInf, world_gen::kNoId};
  }
}

void World::CastRays(std::span<const Eigen::Vector3d> origins_W,
                     std::span<const Eigen::Vector3d> directions_W, double max_range,
                     std::span<RayHit> hits, int ignore_body) const {
  CheckRayArgs("World::CastRays", origins_W.size(), directions_W.size(), hits.size(), max_range);
  if (ignore_body != -1) impl_->CheckBody("World::CastRays", ignore_body);
  for (std::size_t start = 0; start < origins_W.size(); start += kChunkRays) {
    const std::size_t n = std::min(kChunkRays, origins_W.size() - start);
    impl_->CastChunk(origins_W.subspan(start, n), directions_W.subspan(start, n), max_range,
                     hits.subspan(start, n), ignore_body);
  }
}

namespace {

// Closest hit of btCollisionWorld::rayTest, skipping one body.
struct ClosestSkipping : public btCollisionWorld::ClosestRayResultCallback {
  ClosestSkipping(const btVector3& from, const btVector3& to, int ignore_body)
      : ClosestRayResultCallback(from, to), ignore_body_(ignore_body) {}
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    const auto* obj = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    if (obj->getUserIndex() == kKindBody && obj->getUserIndex2() == ignore_body_) return false;
    return ClosestRayResultCallback::needsCollision(proxy);
  }
  int ignore_body_;
};

}  // namespace

void World::CastRaysBulletRayTest(std::span<const Eigen::Vector3d> origins_W,
                                  std::span<const Eigen::Vector3d> directions_W, double max_range,
                                  std::span<RayHit> hits, int ignore_body) const {
  CheckRayArgs("World::CastRaysBulletRayTest", origins_W.size(), directions_W.size(), hits.size(),
               max_range);
  if (ignore_body != -1) impl_->CheckBody("World::CastRaysBulletRayTest", ignore_body);
  for (std::size_t i = 0; i < origins_W.size(); ++i) {
    const btVector3 from = ToBt(origins_W[i]);
    const btVector3 to = ToBt(origins_W[i] + max_range * directions_W[i]);
    ClosestSkipping cb(from, to, ignore_body);
    impl_->world->rayTest(from, to, cb);
    if (cb.hasHit()) {
      hits[i] =
          RayHit{cb.m_closestHitFraction * max_range, impl_->ObstacleId(cb.m_collisionObject)};
    } else {
      hits[i] = RayHit{kInf, world_gen::kNoId};
    }
  }
}

}  // namespace canopy::physics
