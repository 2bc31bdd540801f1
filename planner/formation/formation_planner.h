#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/random.h"
#include "planner/formation/astar_front_end.h"
#include "planner/formation/formation.h"
#include "planner/formation/formation_costs.h"
#include "planner/formation/nlopt_adapter.h"
#include "planner/formation/uniform_bspline.h"
#include "planner/map_interfaces.h"

namespace canopy::planner::formation {

/// The clearance a plan keeps from obstacles (its map's distance) at every sampled instant:
/// min_clearance, except that an agent that starts closer than that (next to a trunk that came
/// into view late) starts from its own start clearance less start_slack and must gain clearance
/// as an escape at escape_acceleration up to escape_rate would, until it has min_clearance
/// again: it moves away, and a swarm that replans next to a trunk can never creep closer tick
/// by tick.
struct ClearanceRule {
  double min_clearance = 0.36;  ///< m, >= 0 (the 0.3 m collision disc with 6 cm to spare).
  double start_slack = 0.06;    ///< m, >= 0.
  double escape_rate = 0.5;     ///< m/s, > 0.
  double escape_acceleration = 1.0;  ///< m/s^2, > 0.
  /// The clearance required at plan time t (s) of an agent that starts at `start_clearance`.
  double Required(double start_clearance, double t) const;
};

/// Configuration of one formation planning solve (PAPER.md section 3).
struct FormationPlannerParams {
  FormationCostWeights weights;       ///< lambda of Eq. (6).
  FrontEndParams front_end;           ///< A* and formation placement.
  LbfgsOptions lbfgs;                 ///< NLopt caps.
  double dt = 0.3;                    ///< Nominal knot interval (<=), s, > 0.
  double max_velocity = 2.5;          ///< v_max of Eq. (10), m/s, > 0.
  double max_acceleration = 3.0;      ///< a_max of Eq. (10), m/s^2, > 0.
  double cruise_speed = 1.8;          ///< Speed of the formation centre in the time allocation,
                                      ///< m/s, (0, max_velocity].
  double min_segment_duration = 0.4;  ///< Shortest plan (and braking manoeuvre), s, > 0.
  double safety_distance = 0.8;       ///< D of Eq. (12), m, > 0: the obstacle cost starts well
                                      ///< before the 0.3 m airframe disc and its map error.
  double reciprocal_distance = 1.0;   ///< D_r of Eq. (13), m, > 0.
  int reciprocal_samples_per_interval = 2;  ///< t_k per knot interval of Eq. (13), >= 1.
  int fit_samples_per_interval = 4;         ///< Polynomial samples per interval in the fit, >= 1.
  double perturbation_stddev = 0.2;     ///< Std-dev of the seeded xy perturbation of the interior
                                        ///< turning points (distributed multi-start), m, >= 0.
  ClearanceRule clearance;              ///< A result is unsafe when a sampled position of any agent
                                        ///< breaks this rule.
  double min_separation = 0.75;         ///< ... or two agents come closer than this, m, >= 0
                                        ///< (two 0.3 m discs touch at 0.6 m).
  int safety_samples_per_interval = 4;  ///< Samples per knot interval of the safety check, >= 1.
  double fallback_inflation = 0.35;     ///< Centre-path inflation of a second A* when the first
                                        ///< (shrunk radius + margin) finds no path, m, > 0.
  double dynamic_slack = 1.5;           ///< ... or its peak speed exceeds this times max_velocity,
                                        ///< or its peak acceleration this squared times
                                        ///< max_acceleration (untrackable), >= 1.
  int max_retries = 2;                  ///< Re-optimisations with a raised weight on the violated
                                        ///< term (obstacle, reciprocal or feasibility), >= 0.
  double column_formation_weight = 1.0;  ///< w_j of J_f and J_b (FormationCost) where the front
                                        ///< end squeezed the formation into a column (squeeze
                                        ///< 0); w_j = max(this, squeeze) in between, 1 in the
                                        ///< open (the paper's uniform term: set 1), [0, 1].
  double slow_retry_factor = 0.5;       ///< When the result is still unsafe after the retries,
                                        ///< solve once more with cruise_speed times this, (0, 1]
                                        ///< (1: no slow retry).
  double retry_weight_growth = 4.0;     ///< Factor on lambda_o (and lambda_r) per retry, > 1.
  void Validate() const;                ///< Throws std::invalid_argument naming the bad field.
};

/// Start state of one agent, W.
struct AgentStartState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< Position, m.
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  ///< Velocity, m/s.
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  ///< Acceleration, m/s^2.
};

/// One planning problem as seen by one UAV (planner_id) on its own map.
struct FormationPlanRequest {
  const DistanceField* map = nullptr;   ///< The planner's map; not owned, non-null.
  std::vector<AgentStartState> starts;  ///< One per agent, in the formation's agent order.
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();  ///< Formation centre goal, W, m.
  Formation formation;                               ///< Reference formation.
  std::uint32_t planner_id = 0;  ///< Index of the planning UAV (seeds the perturbation).
  double t_start = 0.0;          ///< Time of the start states, s (copied to the plan).
  /// Centre path of the plan being flown, from the start on (may be empty): the front end
  /// prefers to stay near it (FrontEndParams::prior_discount).
  std::vector<Eigen::Vector3d> prior_center_path;
  /// false: only the solve at cruise speed (with its max_retries re-optimisations); the slow
  /// retry and the re-solve with routed legs, each as costly as the first, are skipped.
  bool full_cascade = true;
  /// true: the centre path is searched first at one agent's clearance beside the swarm's
  /// narrowest column (NarrowestColumnHalfWidth), so that it keeps out of gaps that only one
  /// file passes where the swarm cannot form one; without such a way on, and for a swarm that
  /// fits one file, at one agent's clearance as otherwise.
  bool column_clearance = false;
};

enum class PlanStatus {
  kOk,                ///< Trajectories are safe by the sampled check.
  kStartInCollision,  ///< Front end: the formation centre start has no clearance.
  kStartOutsideMap,   ///< Front end: the start centre is outside the known map.
  kGoalInCollision,   ///< Front end: the goal is in the known map and blocked.
  kNoPath,            ///< Front end: no path.
  kExpansionLimit,    ///< Front end: A* node cap.
  kOptimizerFailed,   ///< The optimiser produced no finite result.
  kUnsafe,            ///< Still unsafe after max_retries re-optimisations (trajectories kept).
};

/// Name of a status ("ok", "unsafe", ...).
const char* ToString(PlanStatus status);

/// Result of PlanFormation.
struct FormationPlan {
  PlanStatus status = PlanStatus::kNoPath;
  double cost = 0.0;                 ///< Eq. (6) with the nominal weights on this planner's map.
  FormationCostBreakdown breakdown;  ///< Its terms.
  std::vector<UniformBspline> trajectories;  ///< One per agent, same dt and point count.
  double t_start = 0.0;                      ///< Absolute time of spline time 0, s.
  double min_clearance = 0.0;                ///< Smallest sampled obstacle distance, m.
  double clearance_margin = 0.0;             ///< Smallest sampled distance less the clearance
                                             ///< the ClearanceRule requires there, m (< 0:
                                             ///< unsafe).
  double min_separation = 0.0;               ///< Smallest sampled agent-agent distance, m.
  double peak_speed = 0.0;                   ///< Largest sampled speed of any agent, m/s.
  double peak_acceleration = 0.0;            ///< Largest sampled acceleration, m/s^2.
  /// Where the sampled clearance margin is smallest (SafetySample::tightest_point), W, m.
  Eigen::Vector3d tightest_point = Eigen::Vector3d::Zero();
  OptimizerStatus optimizer_status = OptimizerStatus::kFailure;  ///< Of the last run.
  int num_evaluations = 0;    ///< Cost evaluations over all runs.
  int num_retries = 0;        ///< Re-optimisations performed (the slow second solve counts
                              ///< one, and its own retries on top).
  double front_end_ms = 0.0;  ///< Wall time of A* and placement, ms (informative).
  double back_end_ms = 0.0;   ///< Wall time of fit and optimisation, ms (informative).
  FrontEndResult front_end;   ///< The (perturbed) front-end result used as initial guess.
};

/// One UAV's STGO solve for all agents (Peng et al. Sec. V): front end on its own map, seeded
/// perturbation of the interior turning points by planner_id (drawn from
/// Rng::ForStream(rng->NextU64(), planner_id); no perturbation when rng is null), minimum-
/// acceleration polynomial, B-spline fit, L-BFGS on Eq. (6), then the safety check with bounded
/// retries. Throws std::invalid_argument on a malformed request or params.
FormationPlan PlanFormation(const FormationPlanRequest& request,
                            const FormationPlannerParams& params, canopy::Rng* rng);

/// w_j of J_f and J_b per control point (FormationCost): the front end's squeeze (1 formation,
/// 0 column) at the time of knot j - 1, interpolated along the pieces of `durations` between
/// the waypoints of `squeezes` (one more than pieces), never below column_weight.
std::vector<double> SqueezeWeights(const std::vector<double>& squeezes,
                                   const std::vector<double>& durations, double dt,
                                   int num_control_points, double column_weight);

/// The cost problem PlanFormation optimises, for re-scoring a set of trajectories on any map:
/// `end_points` are the targets p_hat_end (e.g. the last control points' end positions).
FormationCostProblem MakeCostProblem(const DistanceField& map, const Formation& formation,
                                     const FormationPlannerParams& params, double dt,
                                     std::vector<Eigen::Vector3d> end_points);

/// The back end alone: L-BFGS on Eq. (6) over the free control points (columns >= 3) of *q,
/// starting from *q and writing the best point back. Throws std::invalid_argument on bad shapes.
OptimizerResult OptimizeFormation(const FormationCostProblem& problem,
                                  const FormationCostWeights& weights, const LbfgsOptions& options,
                                  ControlPoints* q);

/// Control points of all agents' trajectories (same count and dt required).
ControlPoints ControlPointsOf(const std::vector<UniformBspline>& trajectories);

/// Safety figures of trajectories (same point count and dt) sampled samples_per_interval times
/// per knot interval.
struct SafetySample {
  double min_clearance = 0.0;      ///< Smallest obstacle distance of any agent, m.
  double min_separation = 0.0;     ///< Smallest distance between two agents, m.
  double peak_speed = 0.0;         ///< Largest speed of any agent, m/s.
  double peak_acceleration = 0.0;  ///< Largest acceleration of any agent, m/s^2.
  double clearance_margin = 0.0;   ///< Smallest distance less what `rule` requires there
                                   ///< (+infinity without a rule), m.
  /// Where the clearance margin is smallest (without a rule: the clearance), W, m.
  Eigen::Vector3d tightest_point = Eigen::Vector3d::Zero();
};
SafetySample SampleSafety(const DistanceField& map, const std::vector<UniformBspline>& trajectories,
                          int samples_per_interval, const ClearanceRule* rule = nullptr);

}  // namespace canopy::planner::formation
