#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <vector>

#include "world_gen/world_description.h"

namespace canopy::physics {

/// Settings of the dynamics world.
struct WorldConfig {
  double time_step = 1e-3;                                       ///< Fixed physics step, s, > 0.
  Eigen::Vector3d gravity_W = Eigen::Vector3d(0.0, 0.0, -9.81);  ///< Gravity in W, m/s^2.
  /// Throws std::invalid_argument naming the bad field and its value.
  void Validate() const;
};

/// Mass properties and collision shape of one dynamic rigid body. The collision shape is a short
/// cylinder about body z (a quadrotor's disc), centred on the centre of mass.
struct RigidBodyParams {
  double mass = 1.0;  ///< kg, > 0.
  Eigen::Vector3d inertia_B =
      Eigen::Vector3d::Ones();     ///< Principal inertia about B axes, kg m^2, > 0.
  double collision_radius = 0.1;   ///< Disc radius, m, > 0.
  double collision_height = 0.05;  ///< Disc height along body z, m, > 0.
  /// Throws std::invalid_argument naming the bad field and its value.
  void Validate() const;
};

/// Kinematic state of a rigid body's centre of mass.
struct BodyState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();             ///< Position, m.
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();             ///< Velocity, m/s.
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();  ///< Attitude (B to W).
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();             ///< Angular velocity in B, rad/s.
};

/// True when every entry of the state is finite (a NaN state is a crash, not an error).
inline bool IsFinite(const BodyState& s) {
  return s.p_W.allFinite() && s.v_W.allFinite() && s.q_WB.coeffs().allFinite() && s.w_B.allFinite();
}

/// One touching pair found during a step (one event per pair, summed over its contact points).
struct ContactEvent {
  double t = 0.0;       ///< Sim time at the end of the step, s.
  int body = -1;        ///< Body index (the lower one for a body-body contact).
  int other_body = -1;  ///< The other body's index, or -1 when it is static.
  int obstacle_id =
      world_gen::kNoId;  ///< world_gen obstacle id, world_gen::kGroundId, or -1 for a body.
  double impulse = 0.0;  ///< Sum of the normal impulses the solver applied, N s, >= 0.
  Eigen::Vector3d p_W =
      Eigen::Vector3d::Zero();  ///< Deepest contact point (midpoint of A and B), m.
};

/// Result of one ray.
struct RayHit {
  double distance = 0.0;  ///< Along the unit direction, m; +infinity when nothing within range.
  int hit_id = world_gen::kNoId;  ///< Obstacle id, world_gen::kGroundId, kNoId or BodyHitId(body).
};

/// Hit id reported when a ray hits dynamic body `body`.
constexpr int BodyHitId(int body) { return -100 - body; }
/// Inverse of BodyHitId: the body index of a hit id, or -1 when it is not a body.
constexpr int BodyOfHitId(int hit_id) { return hit_id <= -100 ? -100 - hit_id : -1; }

/// A Bullet (double precision) dynamics world built from a WorldDescription: static ground plane,
/// cylinders and boxes, dynamic rigid bodies advanced with a fixed step, contacts per step and
/// batched exact ray casts. Deterministic: the same calls give bit-identical results.
class World {
 public:
  /// Validates `world` and `config` (std::invalid_argument on failure) and builds the scene.
  explicit World(const world_gen::WorldDescription& world, const WorldConfig& config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Adds a dynamic body (mass and diagonal inertia as given, no damping, never deactivated).
  /// Returns its index: 0, 1, ... in order of addition.
  int AddBody(const RigidBodyParams& params, const BodyState& initial);
  int num_bodies() const;
  const RigidBodyParams& body_params(int body) const;

  BodyState GetBodyState(int body) const;
  /// Teleports the body (pose and velocities); its broadphase bounds are updated at once.
  void SetBodyState(int body, const BodyState& state);

  /// Adds force `f_W` (N) acting at point `p_W` (m, W) until the next Step.
  void ApplyForceAtPoint(int body, const Eigen::Vector3d& f_W, const Eigen::Vector3d& p_W);
  /// Adds torque `tau_W` (N m, W) until the next Step.
  void ApplyTorque(int body, const Eigen::Vector3d& tau_W);

  /// One fixed step of time_step (semi-implicit Euler); clears applied forces; collects contacts.
  void Step();
  /// Sim time, s: number of steps times time_step.
  double time() const;
  double time_step() const;
  double ground_z() const;
  const world_gen::WorldDescription& description() const;
  /// Contacts found during the last Step.
  const std::vector<ContactEvent>& contacts() const;

  /// Batched exact ray casting. Culling through Bullet's broadphase tree (an AABB query per chunk
  /// of rays when the chunk is compact, else btDbvtBroadphase::rayTest per ray), then exact
  /// analytic ray-primitive intersection (ground plane, cylinders with caps, boxes, body discs).
  /// `directions_W` must be unit; `max_range` > 0 finite, m; `ignore_body`: a body to skip (the
  /// camera's own vehicle) or -1. All spans must have the same size.
  void CastRays(std::span<const Eigen::Vector3d> origins_W,
                std::span<const Eigen::Vector3d> directions_W, double max_range,
                std::span<RayHit> hits, int ignore_body = -1) const;

  /// Reference caster: one btCollisionWorld::rayTest per ray (benchmark and agreement tests).
  void CastRaysBulletRayTest(std::span<const Eigen::Vector3d> origins_W,
                             std::span<const Eigen::Vector3d> directions_W, double max_range,
                             std::span<RayHit> hits, int ignore_body = -1) const;

  /// Opaque implementation (Bullet objects), defined inside physics/ only.
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::physics
