#include "world_gen/world_description.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace canopy::world_gen {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void Fail(const std::string& what) {
  throw std::invalid_argument("world_gen::Validate: " + what);
}

// Ray against a vertical cylinder with flat caps; returns the entry distance >= 0 or inf.
double IntersectCylinder(const Cylinder& c, double ground_z, const Eigen::Vector3d& o,
                         const Eigen::Vector3d& d) {
  const double z0 = ground_z;
  const double z1 = ground_z + c.height;
  const double ox = o.x() - c.center_W.x();
  const double oy = o.y() - c.center_W.y();
  double t_enter = 0.0;
  double t_exit = kInf;
  // Slab in z.
  if (std::abs(d.z()) < 1e-15) {
    if (o.z() < z0 || o.z() > z1) return kInf;
  } else {
    double ta = (z0 - o.z()) / d.z();
    double tb = (z1 - o.z()) / d.z();
    if (ta > tb) std::swap(ta, tb);
    t_enter = std::max(t_enter, ta);
    t_exit = std::min(t_exit, tb);
  }
  // Infinite cylinder in xy.
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = ox * d.x() + oy * d.y();
  const double cc = ox * ox + oy * oy - c.radius * c.radius;
  if (a < 1e-30) {
    if (cc > 0.0) return kInf;
  } else {
    const double disc = b * b - a * cc;
    if (disc < 0.0) return kInf;
    const double s = std::sqrt(disc);
    // Numerically stable roots.
    const double q = (b >= 0.0) ? -(b + s) : -(b - s);
    double ta = q / a;
    double tb = (q != 0.0) ? cc / q : ta;
    if (ta > tb) std::swap(ta, tb);
    t_enter = std::max(t_enter, ta);
    t_exit = std::min(t_exit, tb);
  }
  if (t_enter > t_exit) return kInf;
  return t_enter;
}

double IntersectBox(const Box& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(box.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d ol = R.transpose() * (o - box.center_W);
  const Eigen::Vector3d dl = R.transpose() * d;
  double t_enter = 0.0;
  double t_exit = kInf;
  for (int k = 0; k < 3; ++k) {
    const double h = box.half_extents[k];
    if (std::abs(dl[k]) < 1e-15) {
      if (ol[k] < -h || ol[k] > h) return kInf;
      continue;
    }
    double ta = (-h - ol[k]) / dl[k];
    double tb = (h - ol[k]) / dl[k];
    if (ta > tb) std::swap(ta, tb);
    t_enter = std::max(t_enter, ta);
    t_exit = std::min(t_exit, tb);
    if (t_enter > t_exit) return kInf;
  }
  return t_enter;
}

double DistanceToCylinder(const Cylinder& c, double ground_z, const Eigen::Vector3d& p) {
  const double radial = std::hypot(p.x() - c.center_W.x(), p.y() - c.center_W.y()) - c.radius;
  const double z_mid = ground_z + 0.5 * c.height;
  const double axial = std::abs(p.z() - z_mid) - 0.5 * c.height;
  const double outside = std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
  return outside + std::min(std::max(radial, axial), 0.0);
}

double DistanceToBox(const Box& box, const Eigen::Vector3d& p) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(box.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d q = (R.transpose() * (p - box.center_W)).cwiseAbs() - box.half_extents;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace

void Validate(const WorldDescription& world) {
  if (!std::isfinite(world.ground_z)) Fail("ground_z is not finite");
  if (!world.bounds_min.allFinite() || !world.bounds_max.allFinite() ||
      (world.bounds_max - world.bounds_min).minCoeff() <= 0.0) {
    Fail("bounds_min must be finite and below bounds_max");
  }
  std::set<int> ids;
  for (const Cylinder& c : world.cylinders) {
    std::ostringstream who;
    who << "cylinder " << c.id << ": ";
    if (c.id < 0) Fail(who.str() + "id must be >= 0");
    if (!ids.insert(c.id).second) Fail(who.str() + "duplicate id");
    if (!c.center_W.allFinite()) Fail(who.str() + "center is not finite");
    if (!(c.radius > 0.0) || !std::isfinite(c.radius)) Fail(who.str() + "radius must be > 0");
    if (!(c.height > 0.0) || !std::isfinite(c.height)) Fail(who.str() + "height must be > 0");
  }
  for (const Box& b : world.boxes) {
    std::ostringstream who;
    who << "box " << b.id << ": ";
    if (b.id < 0) Fail(who.str() + "id must be >= 0");
    if (!ids.insert(b.id).second) Fail(who.str() + "duplicate id");
    if (!b.center_W.allFinite() || !std::isfinite(b.yaw)) Fail(who.str() + "pose is not finite");
    if (!b.half_extents.allFinite() || !(b.half_extents.minCoeff() > 0.0)) {
      Fail(who.str() + "half_extents must be > 0");
    }
  }
}

double IntersectRay(const WorldDescription& world, const Eigen::Vector3d& origin_W,
                    const Eigen::Vector3d& direction_W, double max_range, int* hit_id) {
  const double norm = direction_W.norm();
  if (hit_id) *hit_id = kNoId;
  if (!(norm > 0.0)) return kInf;
  const Eigen::Vector3d d = direction_W / norm;
  double best = kInf;
  int best_id = kNoId;
  if (d.z() < 0.0 && origin_W.z() >= world.ground_z) {
    const double t = (world.ground_z - origin_W.z()) / d.z();
    if (t < best) {
      best = t;
      best_id = kGroundId;
    }
  }
  for (const Cylinder& c : world.cylinders) {
    const double t = IntersectCylinder(c, world.ground_z, origin_W, d);
    if (t < best) {
      best = t;
      best_id = c.id;
    }
  }
  for (const Box& b : world.boxes) {
    const double t = IntersectBox(b, origin_W, d);
    if (t < best) {
      best = t;
      best_id = b.id;
    }
  }
  if (best > max_range) return kInf;
  if (hit_id) *hit_id = best_id;
  return best;
}

double DistanceToObstacles(const WorldDescription& world, const Eigen::Vector3d& p_W,
                           int* nearest_id) {
  double best = kInf;
  int best_id = kNoId;
  for (const Cylinder& c : world.cylinders) {
    const double d = DistanceToCylinder(c, world.ground_z, p_W);
    if (d < best) {
      best = d;
      best_id = c.id;
    }
  }
  for (const Box& b : world.boxes) {
    const double d = DistanceToBox(b, p_W);
    if (d < best) {
      best = d;
      best_id = b.id;
    }
  }
  if (nearest_id) *nearest_id = best_id;
  return best;
}

}  // namespace canopy::world_gen
