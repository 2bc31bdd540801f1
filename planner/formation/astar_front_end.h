#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/formation/formation.h"
#include "planner/map_interfaces.h"

namespace canopy::planner::formation {

/// Front end of the formation planner (Peng et al. Sec. V, PAPER.md section 3).
///
/// A* runs for the formation centre on an 8-connected grid in the horizontal plane at the start
/// centre's height (the forest's obstacles are vertical trunks, so a 3-D search adds cost and no
/// paths). A cell is free when the DistanceField's value there is at least the hard inflation
/// (one agent's clearance, agent_clearance); a cell below the preferred clearance
/// (FormationRadius + safety_margin: the full formation fits) costs extra in proportion to the
/// deficit, so the centre keeps to the middle of gaps and to wide ones, and takes a narrow one
/// only when that saves a long detour (in a dense forest there is often no crossing at even the
/// shrunk formation's width). The heights of the returned points are interpolated between the start and
/// goal heights by the fraction of the xy distance covered. The search ends at the goal cell,
/// or - when the goal lies outside the known map - at the first boundary cell it expands that
/// lies in the goal's direction (a cone of boundary_cone_cos about start->goal; the heuristic
/// pulls towards the goal). When no such cell is reachable, the expanded boundary cell closest to
/// the goal ends the path. The path is then cut at max_path_length (the receding horizon;
/// reached_goal is false when cut).
///
/// Placement: the simplified centre path is resampled at most waypoint_spacing apart; at each
/// waypoint the formation is placed along the path with a scale set by the clearance nearby
/// (the smallest that keeps slot_separation where it is tight, up to full size in the open). Where even the shrunk
/// formation's width does not fit, it squeezes into a column: lateral offsets shrink and the
/// agents string out along the path in the order of their start positions, in one file or (a
/// large swarm) in several side by side (the paper: "when
/// encountering narrow corridors, the formation will shrink and temporarily break").
struct FrontEndParams {
  double resolution = 0.2;           ///< Grid cell edge, m, > 0.
  double shrink_scale = 0.4;         ///< Smallest formation scale at a waypoint, (0, 1].
  double safety_margin = 0.45;       ///< Added to the formation radius for the centre path's
                                     ///< preferred clearance, m, >= 0.
  double boundary_margin = 0.4;      ///< Known map = map box shrunk by this in xy, m, >= 0;
                                     ///< PlanFrontEnd adds FormationRadius so slots stay inside.
  double start_escape_radius = 1.5;  ///< Near the start, cells only need positive distance, m.
  double heuristic_weight = 1.2;     ///< A* heuristic weight (1 = optimal), >= 1.
  int max_expansions = 60000;        ///< Node cap; exceeding it returns kExpansionLimit, > 0.
  double boundary_cone_cos = 0.5;    ///< With the goal beyond the map, a boundary cell ends the
                                     ///< search at once when its direction from the start is
                                     ///< within acos(this) of the goal's; other boundary cells
                                     ///< only when nothing of that kind is reachable, [-1, 1].
  double max_path_length = 8.0;      ///< Planning horizon: the centre path is cut after this
                                     ///< length (receding horizon), m, > 0.
  double agent_clearance = 0.4;      ///< Hard clearance of the centre path: one agent passes
                                     ///< (a 0.3 m disc with 0.1 m to spare; the narrow cost
                                     ///< still prefers wide gaps), m, > 0.
  double narrow_cost = 4.0;          ///< Extra A* cost per metre through a cell whose clearance is
                                     ///< below the preferred clearance, times the relative
                                     ///< deficit, >= 0.
  double waypoint_spacing = 3.0;     ///< Most distance between the placed waypoints, m, > 0
                                     ///< (closer placements demand a new squeeze at every
                                     ///< replan, and the formation slows down).
  double slot_clearance = 0.45;      ///< Clearance left to the outermost slot beside the centre,
                                     ///< m, >= 0; sets each waypoint's scale and squeeze.
  double column_spacing = 0.9;       ///< Distance between agents in a column (along the path
                                     ///< and between its files), m, > 0.
  /// A swarm whose single file would be longer than the planning horizon ((N - 1)
  /// column_spacing > max_path_length: 10 or more UAVs at the defaults) squeezes into files
  /// side by side instead: as many as fit the tightest room along the path, at most
  /// ceil(N / this), at least enough to keep every file within the horizon, >= 1.
  int column_max_agents = 6;
  double slot_separation = 0.8;      ///< Slots keep this far apart: the formation never shrinks
                                     ///< below the scale that gives it (nor below
                                     ///< shrink_scale), m, >= 0.
  double squeeze_window = 1.5;       ///< Arc length before and after a waypoint whose smallest
                                     ///< centre clearance sets its scale and squeeze, m, >= 0.
  double prior_discount = 0.3;       ///< Commitment: a step within prior_radius of the prior
                                     ///< centre path (the plan being flown) costs this fraction
                                     ///< less, so a replan keeps its gap unless another is
                                     ///< clearly better, [0, 1).
  double prior_radius = 0.6;         ///< See prior_discount, m, >= 0.
  /// An agent's leg between two of its placed points that comes closer to an obstacle than
  /// this (0: that runs into one) is routed around it by A*, at agent_clearance or its ends'
  /// clearance if smaller: from inside an obstacle the optimiser's distance gradient may hold the
  /// trajectory there or push it out on the wrong side, m.
  double detour_clearance = 0.0;
  /// A detour longer than this times the straight leg (plus 1 m) is not taken; 0 turns detours
  /// off, >= 0.
  double max_detour_ratio = 3.0;
  void Validate() const;             ///< Throws std::invalid_argument naming the bad field.
};

enum class FrontEndStatus {
  kOk,                ///< Path to the goal or to the known map's boundary.
  kStartInCollision,  ///< The centre's start is inside an obstacle and no free cell is reachable.
  kStartOutsideMap,   ///< The start centre lies outside the known map.
  kGoalInCollision,   ///< The goal lies in the known map but is not free.
  kNoPath,            ///< The reachable free space was exhausted.
  kExpansionLimit,    ///< max_expansions reached before the goal or the boundary.
};

/// Human-readable name of a status ("ok", "no_path", ...).
const char* ToString(FrontEndStatus status);

/// Output of the front end. Points in W, m.
struct FrontEndResult {
  FrontEndStatus status = FrontEndStatus::kNoPath;
  bool reached_goal = false;  ///< True when the path ends at the goal, false at the boundary.
  int num_expansions = 0;     ///< A* nodes expanded.
  double inflation = 0.0;     ///< Clearance used for the centre path, m.
  std::vector<Eigen::Vector3d> center_path;     ///< A* cell centres, start to end.
  std::vector<Eigen::Vector3d> turning_points;  ///< Simplified centre path, first = start.
  /// The turning-point polyline resampled at most waypoint_spacing apart (first = start, every
  /// turning point included); the agents' slots are placed here.
  std::vector<Eigen::Vector3d> waypoints;
  std::vector<double> waypoint_yaws;     ///< Path heading at each waypoint, rad.
  std::vector<double> waypoint_scales;   ///< Formation scale at each waypoint.
  std::vector<double> waypoint_squeezes; ///< 1 = formation shape, 0 = single column.
  /// agent_paths[i][k]: agent i's initial path; k = 0 is its start, k >= 1 its slot at
  /// waypoint k.
  std::vector<std::vector<Eigen::Vector3d>> agent_paths;
};

/// The centre path's preferred clearance, FormationRadius + safety_margin, m.
double PreferredClearance(const Formation& formation, const FrontEndParams& params);

/// A* centre path and its simplification only (no formation placement); used by PlanFrontEnd.
/// `inflation` is the hard clearance, `preferred_inflation` (>= inflation) the one below which a
/// cell pays narrow_cost; line-of-sight shortcuts never run narrower than the stretch of path
/// they replace (nor than preferred_inflation). `result` gets status, reached_goal,
/// num_expansions, inflation, center_path, turning_points.
/// `prior_path` (may be null or empty): the centre path of the plan being flown; steps near it
/// are discounted by prior_discount (see FrontEndParams).
void FindCenterPath(const DistanceField& map, const Eigen::Vector3d& start_W,
                    const Eigen::Vector3d& goal_W, double inflation, double preferred_inflation,
                    const FrontEndParams& params, FrontEndResult* result,
                    const std::vector<Eigen::Vector3d>* prior_path = nullptr);

/// Formation placement on an existing centre path (result->turning_points, which a caller may
/// have perturbed): fills the waypoint fields and agent_paths as PlanFrontEnd does.
void PlaceAgentPaths(const DistanceField& map, const Formation& formation,
                     const std::vector<Eigen::Vector3d>& agent_starts_W,
                     const FrontEndParams& params, FrontEndResult* result);

/// Routes every agent leg of a placement (result->agent_paths, waypoint k-1 to k) that comes
/// closer to an obstacle than detour_clearance around it by A*, at agent_clearance (less where
/// the leg's ends are tighter). Every agent's leg k is then cut into as many pieces as the most
/// bent detour of that leg needs, so that the waypoints of all agents stay aligned; the new
/// waypoints' centre, yaw and scale are interpolated between the leg's ends and their squeeze is
/// the smaller one. Starts and slots stay where they were. Returns whether any leg was routed.
bool RouteBlockedLegs(const DistanceField& map, const FrontEndParams& params,
                      FrontEndResult* result);

/// Half the width of the narrowest column PlaceAgentPaths can squeeze `num_agents` into, m: 0 for
/// a single file, and for a swarm too long for one file within the horizon, its fewest files side
/// by side, column_spacing apart. A centre path narrower than this plus agent_clearance lets the
/// swarm's outer file into a trunk however it squeezes.
double NarrowestColumnHalfWidth(int num_agents, const FrontEndParams& params);

/// Per agent, how far from a waypoint (xy, m) PlaceAgentPaths can put its slot on a straight
/// path: its slot in the formation at full scale, in the column of files that a squeeze strings
/// the swarm into (any number of files the swarm may take), or in a blend of the two, whose
/// offsets along and across the path each lie between the shape's and the column's. A swarm
/// that ends squeezed beside trees near its goal ends that far out. Where the path bends
/// the offsets follow it, which keeps a slot within a few centimetres of this.
std::vector<double> SlotReaches(const Formation& formation, const FrontEndParams& params);

/// The full front end for a formation whose agents start at `agent_starts_W` (one per agent, in
/// the formation's agent order): centre path from their centroid towards goal_W (formation
/// centre), turning points, waypoints, and each agent's initial path through its slots (see the
/// placement rule above). Throws std::invalid_argument on inconsistent sizes.
FrontEndResult PlanFrontEnd(const DistanceField& map, const Formation& formation,
                            const std::vector<Eigen::Vector3d>& agent_starts_W,
                            const Eigen::Vector3d& goal_W, const FrontEndParams& params);

}  // namespace canopy::planner::formation
