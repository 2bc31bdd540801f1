#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <vector>

#include "common/random.h"
#include "physics/world.h"
#include "world_gen/generators.h"

namespace canopy::physics {
namespace {

struct Rays {
  std::vector<Eigen::Vector3d> o, d;
};

Eigen::Vector3d RandomUnit(Rng* rng) {
  while (true) {
    const Eigen::Vector3d v(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
    const double n = v.norm();
    if (n > 0.1 && n <= 1.0) return v / n;
  }
}

// Random rays in the forest: half aimed at a random point of a random trunk (many hits, many
// occlusions), half in random directions.
Rays ForestRays(const world_gen::WorldDescription& w, int n, std::uint64_t seed) {
  Rng rng(seed);
  Rays r;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d o(rng.Uniform(w.bounds_min.x(), w.bounds_max.x()),
                            rng.Uniform(w.bounds_min.y(), w.bounds_max.y()), rng.Uniform(0.2, 5.0));
    Eigen::Vector3d d;
    if (i % 2 == 0) {
      const auto& c = w.cylinders[rng.UniformIndex(w.cylinders.size())];
      const Eigen::Vector3d target(c.center_W.x() + rng.Uniform(-c.radius, c.radius),
                                   c.center_W.y() + rng.Uniform(-c.radius, c.radius),
                                   rng.Uniform(0.0, c.height + 0.5));
      d = (target - o).normalized();
    } else {
      d = RandomUnit(&rng);
    }
    r.o.push_back(o);
    r.d.push_back(d);
  }
  return r;
}

// A 160 x 120, 60 deg camera frame from one origin (the compact-chunk path).
Rays CameraRays(const Eigen::Vector3d& o, double yaw) {
  Rays r;
  const double f = 80.0 / std::tan(M_PI / 6.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int v = 0; v < 120; ++v) {
    for (int u = 0; u < 160; ++u) {
      // Body FLU: forward x, left y, up z.
      const Eigen::Vector3d d_B(f, -(u + 0.5 - 80.0), -(v + 0.5 - 60.0));
      r.o.push_back(o);
      r.d.push_back(R * d_B.normalized());
    }
  }
  return r;
}

// Distance from the ray to obstacle `id` alone (the reference on a one-obstacle world).
double DistanceToObstacle(const world_gen::WorldDescription& w, int id, const Eigen::Vector3d& o,
                          const Eigen::Vector3d& d, double max_range) {
  world_gen::WorldDescription only = w;
  only.cylinders.clear();
  only.boxes.clear();
  for (const auto& c : w.cylinders) {
    if (c.id == id) only.cylinders.push_back(c);
  }
  for (const auto& b : w.boxes) {
    if (b.id == id) only.boxes.push_back(b);
  }
  return world_gen::IntersectRay(only, o, d, max_range);
}

void ExpectAgreesWithReference(const world_gen::WorldDescription& w, const World& world,
                               const Rays& rays, double max_range, int* num_hits) {
  std::vector<RayHit> hits(rays.o.size());
  world.CastRays(rays.o, rays.d, max_range, hits);
  *num_hits = 0;
  int num_ties = 0;
  for (std::size_t i = 0; i < rays.o.size(); ++i) {
    int id = world_gen::kNoId;
    const double t = world_gen::IntersectRay(w, rays.o[i], rays.d[i], max_range, &id);
    if (hits[i].hit_id != id && id >= 0 && hits[i].hit_id >= 0) {
      // Two obstacles entered at the same distance to rounding (overlapping walls with a
      // common face): either id is right when ours is hit at that distance too.
      ASSERT_NEAR(DistanceToObstacle(w, hits[i].hit_id, rays.o[i], rays.d[i], max_range), t, 1e-9)
          << "ray " << i;
      ++num_ties;
    } else {
      ASSERT_EQ(hits[i].hit_id, id) << "ray " << i;
    }
    if (std::isinf(t)) {
      ASSERT_TRUE(std::isinf(hits[i].distance)) << "ray " << i;
    } else {
      ASSERT_NEAR(hits[i].distance, t, 1e-9) << "ray " << i;
      ++*num_hits;
    }
  }
  EXPECT_LE(num_ties, static_cast<int>(rays.o.size()) / 200);
}

TEST(CastRaysTest, AgreesWithExactReferenceOnRandomForestRays) {
  const world_gen::WorldDescription w = world_gen::GenerateForest({}, 1).world;
  const World world(w);
  const Rays rays = ForestRays(w, 6000, 42);
  for (double range : {5.0, 50.0}) {
    int num_hits = 0;
    ExpectAgreesWithReference(w, world, rays, range, &num_hits);
    EXPECT_GT(num_hits, 2000) << "range " << range;  // the test must see many hits
  }
}

TEST(CastRaysTest, AgreesWithExactReferenceOnCameraFrames) {
  const world_gen::WorldDescription w = world_gen::GenerateForest({}, 1).world;
  const World world(w);
  Rng rng(7);
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector3d o(rng.Uniform(-15, 15), rng.Uniform(-8, 8), 1.0);
    const Rays rays = CameraRays(o, rng.Uniform(-M_PI, M_PI));
    int num_hits = 0;
    ExpectAgreesWithReference(w, world, rays, 5.0, &num_hits);
    EXPECT_GT(num_hits, 1000);
  }
}

TEST(CastRaysTest, AgreesWithExactReferenceInWorldsWithWalls) {
  for (const world_gen::WorldDescription& w : {world_gen::GenerateSharpCorner({}, 3).world,
                                               world_gen::GenerateNarrowCorridor({}, 4).world}) {
    ASSERT_FALSE(w.boxes.empty());
    const World world(w);
    Rng rng(45);
    Rays rays;
    for (int i = 0; i < 4000; ++i) {
      rays.o.emplace_back(rng.Uniform(w.bounds_min.x(), w.bounds_max.x()),
                          rng.Uniform(w.bounds_min.y(), w.bounds_max.y()), rng.Uniform(0.2, 3.0));
      if (i % 2 == 0) {
        const auto& b = w.boxes[rng.UniformIndex(w.boxes.size())];
        rays.d.push_back((b.center_W +
                          Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0.0) -
                          rays.o.back())
                             .normalized());
      } else {
        rays.d.push_back(RandomUnit(&rng));
      }
    }
    int num_hits = 0;
    ExpectAgreesWithReference(w, world, rays, 8.0, &num_hits);
    EXPECT_GT(num_hits, 1500) << w.name;
    int box_hits = 0;
    std::vector<RayHit> hits(rays.o.size());
    world.CastRays(rays.o, rays.d, 8.0, hits);
    for (const RayHit& h : hits) {
      for (const auto& b : w.boxes) box_hits += h.hit_id == b.id;
    }
    EXPECT_GT(box_hits, 500) << w.name;
  }
}

TEST(CastRaysTest, AgreesWithBulletRayTest) {
  const world_gen::WorldDescription w = world_gen::GenerateForest({}, 1).world;
  const World world(w);
  const Rays rays = ForestRays(w, 4000, 43);
  std::vector<RayHit> ours(rays.o.size()), bullet(rays.o.size());
  world.CastRays(rays.o, rays.d, 10.0, ours);
  world.CastRaysBulletRayTest(rays.o, rays.d, 10.0, bullet);
  int compared = 0;
  int agree = 0;
  for (std::size_t i = 0; i < rays.o.size(); ++i) {
    if (ours[i].distance == 0.0) continue;  // origin inside a trunk: Bullet reports no hit
    ++compared;
    if (ours[i].hit_id != bullet[i].hit_id) continue;
    if (std::isinf(ours[i].distance)) {
      EXPECT_TRUE(std::isinf(bullet[i].distance));
      ++agree;
      continue;
    }
    // Bullet's GJK convex cast stops within its tolerance of the exact surface, and its
    // shapes have rounded (margin) edges: centimetre-level at worst.
    EXPECT_NEAR(ours[i].distance, bullet[i].distance, 1e-2) << "ray " << i;
    if (std::abs(ours[i].distance - bullet[i].distance) <= 1e-3) ++agree;
  }
  EXPECT_GT(compared, 3500);
  // Only grazing rays may disagree on what they hit, or by more than a millimetre.
  EXPECT_GE(agree, static_cast<int>(0.99 * compared)) << agree << " of " << compared;
}

TEST(CastRaysTest, SeesBodiesAndSkipsTheIgnoredOne) {
  world_gen::WorldDescription w = world_gen::GenerateEmpty({}).world;
  World world(w);
  RigidBodyParams p;
  p.collision_radius = 0.3;
  p.collision_height = 0.1;
  BodyState s;
  s.p_W = Eigen::Vector3d(3.0, 0.0, 1.0);
  const int b0 = world.AddBody(p, s);
  s.p_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  const int b1 = world.AddBody(p, s);
  const std::vector<Eigen::Vector3d> o{Eigen::Vector3d(0.0, 0.0, 1.0)};
  const std::vector<Eigen::Vector3d> d{Eigen::Vector3d::UnitX()};
  std::vector<RayHit> hit(1);
  for (auto cast : {&World::CastRays, &World::CastRaysBulletRayTest}) {
    (world.*cast)(o, d, 5.0, hit, b1);
    EXPECT_EQ(hit[0].hit_id, BodyHitId(b0));
    EXPECT_NEAR(hit[0].distance, 2.7, 1e-3);
    EXPECT_EQ(BodyOfHitId(hit[0].hit_id), b0);
  }
  world.CastRays(o, d, 5.0, hit, -1);
  EXPECT_EQ(hit[0].hit_id, BodyHitId(b1));  // the origin is inside body 1
  EXPECT_EQ(hit[0].distance, 0.0);
  // Move body 0 away: the broadphase follows at once.
  s.p_W = Eigen::Vector3d(3.0, 2.0, 1.0);
  world.SetBodyState(b0, s);
  world.CastRays(o, d, 5.0, hit, b1);
  EXPECT_EQ(hit[0].hit_id, world_gen::kNoId);
  EXPECT_TRUE(std::isinf(hit[0].distance));
}

TEST(CastRaysTest, RejectsBadArguments) {
  const World world(world_gen::GenerateEmpty({}).world);
  std::vector<Eigen::Vector3d> o(2, Eigen::Vector3d::Zero()), d(2, Eigen::Vector3d::UnitX());
  std::vector<RayHit> hits(1);
  EXPECT_THROW(world.CastRays(o, d, 5.0, hits), std::invalid_argument);
  hits.resize(2);
  EXPECT_THROW(world.CastRays(o, d, 0.0, hits), std::invalid_argument);
  EXPECT_THROW(world.CastRays(o, d, 5.0, hits, 3), std::invalid_argument);
}

TEST(CastRaysTest, IsDeterministic) {
  const world_gen::WorldDescription w = world_gen::GenerateForest({}, 2).world;
  const World world(w);
  const Rays rays = ForestRays(w, 3000, 44);
  std::vector<RayHit> a(rays.o.size()), b(rays.o.size());
  world.CastRays(rays.o, rays.d, 5.0, a);
  world.CastRays(rays.o, rays.d, 5.0, b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(&a[i].distance, &b[i].distance, sizeof(double)));
    EXPECT_EQ(a[i].hit_id, b[i].hit_id);
  }
}

}  // namespace
}  // namespace canopy::physics
