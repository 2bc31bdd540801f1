#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "world_gen/world_description.h"

namespace canopy::world_gen {

/// A generated world with the start and goal it was laid out for (formation centre, W, m).
struct GeneratedWorld {
  WorldDescription world;
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
};

/// Random forest of vertical trunks, placed by Poisson-disk dart throwing. Defaults are the
/// paper's environment (ego-planner-swarm random_forest): 200 trees on 36 x 20 m,
/// trunk diameter 0.25-1.05 m, centres >= 1.2 m apart.
struct ForestParams {
  Eigen::Vector2d area_min = Eigen::Vector2d(-18.0, -10.0);  ///< Tree region corner, m.
  Eigen::Vector2d area_max = Eigen::Vector2d(18.0, 10.0);    ///< Tree region corner, m.
  int num_trees = 200;            ///< Trees to place, >= 0; ignored when density > 0.
  double density = 0.0;           ///< Trees per m^2; > 0 overrides num_trees.
  double min_diameter = 0.25;     ///< Trunk diameter lower bound, m, > 0.
  double max_diameter = 1.05;     ///< Trunk diameter upper bound, m, >= min_diameter.
  double min_spacing = 1.2;       ///< Minimum centre-to-centre distance, m, >= 0.
  double min_gap = 0.0;           ///< Minimum surface-to-surface distance, m, >= 0.
  double min_height = 4.0;        ///< Trunk height lower bound, m, > 0.
  double max_height = 4.0;        ///< Trunk height upper bound, m, >= min_height.
  Eigen::Vector3d start_W = Eigen::Vector3d(-20.0, 0.0, 1.0);  ///< Formation start, m.
  Eigen::Vector3d goal_W = Eigen::Vector3d(20.0, 0.0, 1.0);    ///< Formation goal, m.
  double keep_out_radius = 3.0;   ///< No trunk closer than this to start or goal (xy), m, >= 0.
  double margin = 4.0;            ///< World bounds extend this far in x beyond the area, start
                                  ///< and goal, m; in y they are the area's (fly through, not
                                  ///< around).
  int max_attempts = 200000;      ///< Dart-throwing attempts before giving up, > 0.
  void Validate() const;          ///< Throws std::invalid_argument naming the bad field.
};

/// L-shaped corridor: the first leg runs along +x, the second along +y behind the corner,
/// hidden from the first leg by the inner wall; `num_obstacles` poles stand in the second leg
/// close to the corner, where a vehicle looking along its velocity sees them late.
struct SharpCornerParams {
  double corridor_width = 5.0;    ///< m, > 0.
  double leg1_length = 14.0;      ///< From start to the corner's inner wall, m, > 0.
  double leg2_length = 14.0;      ///< From the corner to the goal, m, > 0.
  double wall_height = 4.0;       ///< m, > 0.
  double wall_thickness = 0.3;    ///< m, > 0.
  int num_obstacles = 4;          ///< Poles in the second leg, >= 0.
  double obstacle_diameter = 0.5; ///< m, > 0.
  double obstacle_zone = 5.0;     ///< Poles stand within this distance past the corner, m, > 0.
  double flight_height = 1.0;     ///< Start and goal z, m.
  int max_attempts = 10000;       ///< > 0.
  void Validate() const;
};

/// Two parallel walls forming a corridor along x that is narrower than the formation, with
/// funnel walls leading into it, and a sparse forest before and after it.
struct NarrowCorridorParams {
  double corridor_width = 2.4;    ///< Free width between the walls, m, > 0.
  double corridor_length = 8.0;   ///< m, > 0.
  double funnel_width = 10.0;     ///< Opening of the funnel, m, >= corridor_width.
  double funnel_length = 4.0;     ///< m, > 0.
  double wall_height = 4.0;       ///< m, > 0.
  double wall_thickness = 0.3;    ///< m, > 0.
  int num_trees = 20;             ///< Trees scattered before and after, >= 0.
  double approach_length = 10.0;  ///< Free region before and after the funnel, m, > 0.
  double flight_height = 1.0;     ///< m.
  void Validate() const;
};

/// An empty world: ground only.
struct EmptyParams {
  Eigen::Vector2d bounds_min = Eigen::Vector2d(-20.0, -20.0);
  Eigen::Vector2d bounds_max = Eigen::Vector2d(20.0, 20.0);
  Eigen::Vector3d start_W = Eigen::Vector3d(-10.0, 0.0, 1.0);
  Eigen::Vector3d goal_W = Eigen::Vector3d(10.0, 0.0, 1.0);
  void Validate() const;
};

/// Same params and seed give the same world; different seeds give different worlds.
/// Throws std::invalid_argument on bad params and std::runtime_error when the forest cannot be
/// placed within max_attempts.
GeneratedWorld GenerateForest(const ForestParams& params, std::uint64_t seed);
GeneratedWorld GenerateSharpCorner(const SharpCornerParams& params, std::uint64_t seed);
GeneratedWorld GenerateNarrowCorridor(const NarrowCorridorParams& params, std::uint64_t seed);
GeneratedWorld GenerateEmpty(const EmptyParams& params);

}  // namespace canopy::world_gen
