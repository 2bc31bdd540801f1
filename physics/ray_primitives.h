#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace canopy::physics {

/// Exact ray-primitive intersections used by World::CastRays after broadphase culling. Plain
/// Eigen, no Bullet. Every function takes a ray origin `o` and a unit direction `d` (both W) and
/// returns the entry distance t >= 0 along `d` (0 when `o` is inside), or +infinity on a miss.
/// The formulas are those of world_gen::IntersectRay, so both agree to rounding.
namespace ray {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A vertical cylinder with flat caps: axis through (cx, cy), z in [z0, z1].
struct VerticalCylinder {
  double cx = 0.0;  ///< Axis x, m.
  double cy = 0.0;  ///< Axis y, m.
  double r2 = 0.0;  ///< Radius squared, m^2.
  double z0 = 0.0;  ///< Bottom cap z, m.
  double z1 = 0.0;  ///< Top cap z, m.
  int id = 0;       ///< Hit id reported for this primitive.
  int order = 0;    ///< Tie-break rank: of two equal distances the lower rank wins.
};

/// A box rotated about W z: centre, rotation R_WL (local-to-world) and half extents.
struct OrientedBox {
  Eigen::Matrix3d R_LW = Eigen::Matrix3d::Identity();  ///< World-to-local rotation (R_WL^T).
  Eigen::Vector3d c_W = Eigen::Vector3d::Zero();       ///< Centre, m.
  Eigen::Vector3d half = Eigen::Vector3d::Ones();      ///< Half extents along local axes, m.
  int id = 0;                                          ///< Hit id reported for this primitive.
  int order = 0;  ///< Tie-break rank: of two equal distances the lower rank wins.
};

/// A cylinder about the local z axis of a posed body (a rigid body's collision disc).
struct BodyCylinder {
  Eigen::Matrix3d R_BW = Eigen::Matrix3d::Identity();  ///< World-to-body rotation.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();       ///< Body centre, m.
  double r2 = 0.0;                                     ///< Radius squared, m^2.
  double half_height = 0.0;                            ///< Half height along body z, m.
  int id = 0;                                          ///< Hit id reported for this primitive.
  int order = 0;  ///< Tie-break rank: of two equal distances the lower rank wins.
};

/// Tie-break ranks follow world_gen::IntersectRay's order: ground, cylinders, boxes, then bodies.
inline constexpr int kGroundOrder = -1;
inline constexpr int kBodyOrderBase = 1 << 28;

/// Keeps the nearer hit; on equal distance the lower rank, so that the result does not depend
/// on the order in which candidates are visited.
inline void KeepNearest(double t, int id, int order, double* best, int* best_id, int* best_order) {
  if (t < *best || (t == *best && t < kInf && order < *best_order)) {
    *best = t;
    *best_id = id;
    *best_order = order;
  }
}

/// Ground plane z = ground_z, hit only from above (as world_gen::IntersectRay).
inline double IntersectGround(double ground_z, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  if (d.z() < 0.0 && o.z() >= ground_z) return (ground_z - o.z()) / d.z();
  return kInf;
}

/// Slab [lo, hi] along one axis; narrows [t_enter, t_exit]. Returns false on a miss.
inline bool ClipSlab(double o, double d, double lo, double hi, double* t_enter, double* t_exit) {
  if (std::abs(d) < 1e-15) return !(o < lo || o > hi);
  double ta = (lo - o) / d;
  double tb = (hi - o) / d;
  if (ta > tb) std::swap(ta, tb);
  *t_enter = std::max(*t_enter, ta);
  *t_exit = std::min(*t_exit, tb);
  return true;
}

/// Infinite cylinder x^2 + y^2 = r2 about local z, ray (ox, oy) + t (dx, dy); narrows the
/// interval. Numerically stable roots. Returns false on a miss.
inline bool ClipCircle(double ox, double oy, double dx, double dy, double r2, double* t_enter,
                       double* t_exit) {
  const double a = dx * dx + dy * dy;
  const double b = ox * dx + oy * dy;
  const double cc = ox * ox + oy * oy - r2;
  if (a < 1e-30) return !(cc > 0.0);
  const double disc = b * b - a * cc;
  if (disc < 0.0) return false;
  const double s = std::sqrt(disc);
  const double q = (b >= 0.0) ? -(b + s) : -(b - s);
  double ta = q / a;
  double tb = (q != 0.0) ? cc / q : ta;
  if (ta > tb) std::swap(ta, tb);
  *t_enter = std::max(*t_enter, ta);
  *t_exit = std::min(*t_exit, tb);
  return true;
}

inline double Intersect(const VerticalCylinder& c, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& d) {
  double t_enter = 0.0;
  double t_exit = kInf;
  if (!ClipCircle(o.x() - c.cx, o.y() - c.cy, d.x(), d.y(), c.r2, &t_enter, &t_exit)) return kInf;
  if (!ClipSlab(o.z(), d.z(), c.z0, c.z1, &t_enter, &t_exit)) return kInf;
  return t_enter > t_exit ? kInf : t_enter;
}

inline double Intersect(const OrientedBox& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d ol = b.R_LW * (o - b.c_W);
  const Eigen::Vector3d dl = b.R_LW * d;
  double t_enter = 0.0;
  double t_exit = kInf;
  for (int k = 0; k < 3; ++k) {
    if (!ClipSlab(ol[k], dl[k], -b.half[k], b.half[k], &t_enter, &t_exit)) return kInf;
    if (t_enter > t_exit) return kInf;
  }
  return t_enter;
}

inline double Intersect(const BodyCylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d ol = c.R_BW * (o - c.p_W);
  const Eigen::Vector3d dl = c.R_BW * d;
  double t_enter = 0.0;
  double t_exit = kInf;
  if (!ClipCircle(ol.x(), ol.y(), dl.x(), dl.y(), c.r2, &t_enter, &t_exit)) return kInf;
  if (!ClipSlab(ol.z(), dl.z(), -c.half_height, c.half_height, &t_enter, &t_exit)) return kInf;
  return t_enter > t_exit ? kInf : t_enter;
}

}  // namespace ray
}  // namespace canopy::physics
