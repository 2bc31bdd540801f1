#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace canopy::world_gen {

/// A vertical cylinder standing on the ground (a tree trunk or a pole). Frame W (ENU, z up).
struct Cylinder {
  int id = 0;                                  ///< Unique among all obstacles of a world.
  std::string kind = "tree";                   ///< Free-form category ("tree", "pole", ...).
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  ///< Axis position in the xy plane, m.
  double radius = 0.25;                        ///< m, > 0.
  double height = 4.0;                         ///< m, > 0; spans z in [ground_z, ground_z + height].
  bool operator==(const Cylinder&) const = default;
};

/// An axis-aligned-in-z box rotated by `yaw` about W z (a wall or a block).
struct Box {
  int id = 0;                                  ///< Unique among all obstacles of a world.
  std::string kind = "wall";                   ///< Free-form category ("wall", ...).
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();        ///< Box centre, m.
  Eigen::Vector3d half_extents = Eigen::Vector3d::Ones();     ///< Half sizes along box axes, m, > 0.
  double yaw = 0.0;                            ///< Rotation about W z, rad.
  bool operator==(const Box&) const = default;
};

/// Plain description of a static world: what physics builds and what the renderer draws.
struct WorldDescription {
  std::string name = "empty";                  ///< Generator or file name, informative only.
  double ground_z = 0.0;                       ///< Height of the ground plane, m.
  /// Operating area, m: vehicles are to stay inside it (the planners treat its border as an
  /// obstacle, as ego-planner-swarm's bounded map does).
  Eigen::Vector2d bounds_min = Eigen::Vector2d(-20.0, -20.0);
  Eigen::Vector2d bounds_max = Eigen::Vector2d(20.0, 20.0);
  std::vector<Cylinder> cylinders;
  std::vector<Box> boxes;
  bool operator==(const WorldDescription&) const = default;

  /// Number of obstacles (cylinders + boxes); the ground is not counted.
  int num_obstacles() const { return static_cast<int>(cylinders.size() + boxes.size()); }
};

/// Obstacle id used for the ground plane in hits and contacts.
inline constexpr int kGroundId = -2;
/// Id meaning "nothing" (no hit).
inline constexpr int kNoId = -1;

/// Throws std::invalid_argument naming the first bad field (non-positive sizes, duplicate ids,
/// non-finite values, empty bounds).
void Validate(const WorldDescription& world);

/// Exact ray-scene intersection against the description (ground, cylinders with flat caps,
/// boxes). `direction_W` need not be unit. Returns the distance along the normalised direction,
/// or +infinity when nothing is hit within `max_range`. `hit_id` gets the obstacle id,
/// kGroundId or kNoId. Brute force over all obstacles: the reference for faster ray casters.
double IntersectRay(const WorldDescription& world, const Eigen::Vector3d& origin_W,
                    const Eigen::Vector3d& direction_W, double max_range, int* hit_id = nullptr);

/// Signed distance from a point to the nearest obstacle surface (cylinders and boxes, not the
/// ground), m; negative inside. +infinity in a world without obstacles. Brute force.
double DistanceToObstacles(const WorldDescription& world, const Eigen::Vector3d& p_W,
                           int* nearest_id = nullptr);

}  // namespace canopy::world_gen
