#include "planner/formation/formation_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/check.h"
#include "planner/formation/min_accel_polynomial.h"

namespace canopy::planner::formation {
namespace {

// How much closer than its start a formation that starts inside min_clearance may come, m.
constexpr double kStartClearanceSlack = 0.06;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

PlanStatus FromFrontEnd(FrontEndStatus s) {
  switch (s) {
    case FrontEndStatus::kOk:
      return PlanStatus::kOk;
    case FrontEndStatus::kStartInCollision:
      return PlanStatus::kStartInCollision;
    case FrontEndStatus::kStartOutsideMap:
      return PlanStatus::kStartOutsideMap;
    case FrontEndStatus::kGoalInCollision:
      return PlanStatus::kGoalInCollision;
    case FrontEndStatus::kNoPath:
      return PlanStatus::kNoPath;
    case FrontEndStatus::kExpansionLimit:
      return PlanStatus::kExpansionLimit;
  }
  return PlanStatus::kNoPath;
}

// Seeded xy perturbation of the interior turning points, kept only where the centre stays free
// and the segments to its neighbours keep clearance (checked at the path's inflation).
void PerturbTurningPoints(const DistanceField& map, double stddev, canopy::Rng* rng,
                          FrontEndResult* fe) {
  std::vector<Eigen::Vector3d>& tp = fe->turning_points;
  for (size_t k = 1; k + 1 < tp.size(); ++k) {
    const Eigen::Vector3d candidate =
        tp[k] + Eigen::Vector3d(rng->Normal(0.0, stddev), rng->Normal(0.0, stddev), 0.0);
    bool ok = true;
    for (const Eigen::Vector3d* other : {&tp[k - 1], &tp[k + 1]}) {
      const double len = (candidate - *other).norm();
      const int steps = std::max(1, static_cast<int>(std::ceil(len / 0.1)));
      for (int s = 1; s <= steps && ok; ++s) {
        const Eigen::Vector3d p =
            candidate + (*other - candidate) * (static_cast<double>(s) / steps);
        const bool near_start = (p - tp.front()).norm() < 1e-9;
        ok = near_start || map.Distance(p) >= fe->inflation;
      }
      ok = ok && map.Distance(candidate) >= fe->inflation;
    }
    if (ok) tp[k] = candidate;
  }
}

constexpr int kMaxTimeScalingRounds = 4;
// Shortest time allocated to one waypoint piece, s.
constexpr double kMinPieceDuration = 0.05;
// Only gross violations stretch time; moderate ones are left to J_d.
constexpr double kTimeScalingThreshold = 1.15;

// How far each segment of a polynomial exceeds the limits, as a time-scaling factor (> 1 means
// too fast): max(v_peak / v_max, sqrt(a_peak / a_max)) over samples of the segment; the ratios
// are max-accumulated into *ratios (one per segment).
void AccumulateSegmentLimitRatios(const MinAccelPolynomial& poly,
                                  const FormationPlannerParams& params,
                                  std::vector<double>* ratios) {
  constexpr int kSamplesPerSegment = 12;
  double t0 = 0.0;
  for (int seg = 0; seg < poly.num_segments(); ++seg) {
    const double d = poly.durations()[seg];
    for (int k = 0; k <= kSamplesPerSegment; ++k) {
      const double t = t0 + d * k / kSamplesPerSegment;
      (*ratios)[seg] = std::max({(*ratios)[seg], poly.Evaluate(t, 1).norm() / params.max_velocity,
                                 std::sqrt(poly.Evaluate(t, 2).norm() / params.max_acceleration)});
    }
    t0 += d;
  }
}

std::vector<double> PackFree(const ControlPoints& q) {
  std::vector<double> x;
  for (const Eigen::Matrix3Xd& qi : q) {
    for (Eigen::Index j = kFirstFreeControlPoint; j < qi.cols(); ++j) {
      x.insert(x.end(), {qi(0, j), qi(1, j), qi(2, j)});
    }
  }
  return x;
}

void UnpackFree(const std::vector<double>& x, ControlPoints* q) {
  size_t k = 0;
  for (Eigen::Matrix3Xd& qi : *q) {
    for (Eigen::Index j = kFirstFreeControlPoint; j < qi.cols(); ++j) {
      qi(0, j) = x[k];
      qi(1, j) = x[k + 1];
      qi(2, j) = x[k + 2];
      k += 3;
    }
  }
}

// Within the dynamic limits stretched by dynamic_slack (speed) and its square (acceleration,
// as for a time scaling): the airframe can still track it.
bool DynamicsOk(const FormationPlan& plan, const FormationPlannerParams& params) {
  return plan.peak_speed <= params.dynamic_slack * params.max_velocity &&
         plan.peak_acceleration <=
             params.dynamic_slack * params.dynamic_slack * params.max_acceleration;
}

}  // namespace

void FormationPlannerParams::Validate() const {
  auto fail = [](const char* field, double value) {
    throw std::invalid_argument(std::string("FormationPlannerParams::Validate: ") + field + " = " +
                                std::to_string(value));
  };
  weights.Validate();
  front_end.Validate();
  lbfgs.Validate();
  if (!(dt > 0.0)) fail("dt", dt);
  if (!(max_velocity > 0.0)) fail("max_velocity", max_velocity);
  if (!(max_acceleration > 0.0)) fail("max_acceleration", max_acceleration);
  if (!(cruise_speed > 0.0 && cruise_speed <= max_velocity)) fail("cruise_speed", cruise_speed);
  if (!(min_segment_duration > 0.0)) fail("min_segment_duration", min_segment_duration);
  if (!(safety_distance > 0.0)) fail("safety_distance", safety_distance);
  if (!(reciprocal_distance > 0.0)) fail("reciprocal_distance", reciprocal_distance);
  if (reciprocal_samples_per_interval < 1) {
    fail("reciprocal_samples_per_interval", reciprocal_samples_per_interval);
  }
  if (fit_samples_per_interval < 1) fail("fit_samples_per_interval", fit_samples_per_interval);
  if (!(perturbation_stddev >= 0.0)) fail("perturbation_stddev", perturbation_stddev);
  if (!(min_clearance >= 0.0)) fail("min_clearance", min_clearance);
  if (!(min_separation >= 0.0)) fail("min_separation", min_separation);
  if (safety_samples_per_interval < 1) {
    fail("safety_samples_per_interval", safety_samples_per_interval);
  }
  if (max_retries < 0) fail("max_retries", max_retries);
  if (!(dynamic_slack >= 1.0)) fail("dynamic_slack", dynamic_slack);
  if (!(fallback_inflation > 0.0)) fail("fallback_inflation", fallback_inflation);
  if (!(retry_weight_growth > 1.0)) fail("retry_weight_growth", retry_weight_growth);
  if (!(slow_retry_factor > 0.0 && slow_retry_factor <= 1.0)) {
    fail("slow_retry_factor", slow_retry_factor);
  }
  if (!(column_formation_weight >= 0.0 && column_formation_weight <= 1.0)) {
    fail("column_formation_weight", column_formation_weight);
  }
}

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kStartInCollision:
      return "start_in_collision";
    case PlanStatus::kStartOutsideMap:
      return "start_outside_map";
    case PlanStatus::kGoalInCollision:
      return "goal_in_collision";
    case PlanStatus::kNoPath:
      return "no_path";
    case PlanStatus::kExpansionLimit:
      return "expansion_limit";
    case PlanStatus::kOptimizerFailed:
      return "optimizer_failed";
    case PlanStatus::kUnsafe:
      return "unsafe";
  }
  return "unknown";
}

std::vector<double> SqueezeWeights(const std::vector<double>& squeezes,
                                   const std::vector<double>& durations, double dt,
                                   int num_control_points, double column_weight) {
  CANOPY_REQUIRE(squeezes.size() == durations.size() + 1,
                 squeezes.size() << " squeezes for " << durations.size() << " pieces");
  std::vector<double> w(static_cast<size_t>(num_control_points), 1.0);
  if (column_weight >= 1.0) return w;
  for (int j = 0; j < num_control_points; ++j) {
    // Control point j weighs most on the position at knot j - 1.
    double t = std::max(0.0, (j - 1) * dt);
    size_t k = 0;
    while (k < durations.size() && t > durations[k]) t -= durations[k++];
    double squeeze = squeezes.back();
    if (k < durations.size()) {
      const double f = durations[k] > 0.0 ? std::clamp(t / durations[k], 0.0, 1.0) : 1.0;
      squeeze = (1.0 - f) * squeezes[k] + f * squeezes[k + 1];
    }
    w[static_cast<size_t>(j)] = std::max(column_weight, std::clamp(squeeze, 0.0, 1.0));
  }
  return w;
}

FormationCostProblem MakeCostProblem(const DistanceField& map, const Formation& formation,
                                     const FormationPlannerParams& params, double dt,
                                     std::vector<Eigen::Vector3d> end_points) {
  FormationCostProblem problem;
  problem.map = &map;
  problem.formation = formation;
  problem.dt = dt;
  problem.max_velocity = params.max_velocity;
  problem.max_acceleration = params.max_acceleration;
  problem.safety_distance = params.safety_distance;
  problem.reciprocal_distance = params.reciprocal_distance;
  problem.reciprocal_samples_per_interval = params.reciprocal_samples_per_interval;
  problem.end_points = std::move(end_points);
  return problem;
}

ControlPoints ControlPointsOf(const std::vector<UniformBspline>& trajectories) {
  CANOPY_REQUIRE(!trajectories.empty(), "trajectories is empty");
  ControlPoints q;
  for (const UniformBspline& b : trajectories) {
    CANOPY_REQUIRE(b.num_control_points() == trajectories.front().num_control_points() &&
                       b.dt() == trajectories.front().dt(),
                   "trajectories differ in point count or dt");
    q.push_back(b.control_points());
  }
  return q;
}

std::vector<UniformBspline> BrakingTrajectories(const std::vector<AgentStartState>& starts,
                                                const FormationPlannerParams& params) {
  params.Validate();
  CANOPY_REQUIRE(!starts.empty(), "starts is empty");
  double duration = params.min_segment_duration;
  for (const AgentStartState& s : starts) {
    CANOPY_REQUIRE(s.p_W.allFinite() && s.v_W.allFinite() && s.a_W.allFinite(),
                   "starts holds a non-finite state");
    duration = std::max(duration, 1.5 * s.v_W.norm() / params.max_acceleration);
  }
  std::vector<UniformBspline> out;
  for (const AgentStartState& s : starts) {
    Eigen::Matrix3Xd waypoints(3, 2);
    waypoints.col(0) = s.p_W;
    waypoints.col(1) = s.p_W + 0.5 * duration * s.v_W;
    const MinAccelPolynomial poly = SolveMinAccelPolynomial(waypoints, {duration}, s.v_W, s.a_W);
    out.push_back(
        FitUniformBspline(poly, params.dt, s.p_W, s.v_W, s.a_W, params.fit_samples_per_interval));
  }
  return out;
}

void SampleSafety(const DistanceField& map, const std::vector<UniformBspline>& trajectories,
                  int samples_per_interval, double* min_clearance, double* min_separation,
                  double* peak_speed, double* peak_acceleration) {
  CANOPY_REQUIRE(!trajectories.empty() && samples_per_interval >= 1,
                 "need trajectories and samples_per_interval >= 1");
  const UniformBspline& first = trajectories.front();
  const int num_samples = (first.num_control_points() - 3) * samples_per_interval + 1;
  double clearance = std::numeric_limits<double>::infinity();
  double separation = std::numeric_limits<double>::infinity();
  double speed = 0.0;
  double acceleration = 0.0;
  const bool peaks = peak_speed != nullptr || peak_acceleration != nullptr;
  std::vector<Eigen::Vector3d> p(trajectories.size());
  for (int k = 0; k < num_samples; ++k) {
    const double t = first.duration() * k / std::max(1, num_samples - 1);
    for (size_t i = 0; i < trajectories.size(); ++i) {
      p[i] = trajectories[i].Position(t);
      clearance = std::min(clearance, map.Distance(p[i]));
      if (peaks) {
        speed = std::max(speed, trajectories[i].Velocity(t).norm());
        acceleration = std::max(acceleration, trajectories[i].Acceleration(t).norm());
      }
    }
    for (size_t a = 0; a < p.size(); ++a) {
      for (size_t b = a + 1; b < p.size(); ++b)
        separation = std::min(separation, (p[a] - p[b]).norm());
    }
  }
  if (min_clearance != nullptr) *min_clearance = clearance;
  if (min_separation != nullptr) *min_separation = separation;
  if (peak_speed != nullptr) *peak_speed = speed;
  if (peak_acceleration != nullptr) *peak_acceleration = acceleration;
}

OptimizerResult OptimizeFormation(const FormationCostProblem& problem,
                                  const FormationCostWeights& weights, const LbfgsOptions& options,
                                  ControlPoints* q) {
  CANOPY_REQUIRE(q != nullptr && !q->empty(), "q is null or empty");
  for (const Eigen::Matrix3Xd& qi : *q) {
    CANOPY_REQUIRE(qi.cols() == q->front().cols() && qi.cols() > kFirstFreeControlPoint,
                   "agents need the same count (> 3) of control points");
  }
  std::vector<double> x = PackFree(*q);
  ControlPoints work = *q;
  ControlPoints grad;
  const CostCallback callback = [&](const std::vector<double>& xv, std::vector<double>* g) {
    UnpackFree(xv, &work);
    const double value = EvaluateFormationCost(problem, weights, work, g ? &grad : nullptr);
    if (g != nullptr) {
      size_t k = 0;
      for (const Eigen::Matrix3Xd& gi : grad) {
        for (Eigen::Index j = kFirstFreeControlPoint; j < gi.cols(); ++j) {
          (*g)[k] = gi(0, j);
          (*g)[k + 1] = gi(1, j);
          (*g)[k + 2] = gi(2, j);
          k += 3;
        }
      }
    }
    return value;
  };
  const OptimizerResult r = MinimizeLbfgs(callback, &x, options);
  UnpackFree(x, q);
  return r;
}

FormationPlan PlanFormation(const FormationPlanRequest& request,
                            const FormationPlannerParams& params, canopy::Rng* rng) {
  params.Validate();
  request.formation.Validate();
  CANOPY_REQUIRE(request.map != nullptr, "request.map is null");
  CANOPY_REQUIRE(static_cast<int>(request.starts.size()) == request.formation.num_agents(),
                 "request.starts has " << request.starts.size() << " entries for "
                                       << request.formation.num_agents() << " agents");
  for (const AgentStartState& s : request.starts) {
    CANOPY_REQUIRE(s.p_W.allFinite() && s.v_W.allFinite() && s.a_W.allFinite(),
                   "request.starts holds a non-finite state");
  }
  CANOPY_REQUIRE(request.goal_W.allFinite(), "request.goal_W is not finite");
  const DistanceField& map = *request.map;
  const int num_agents = request.formation.num_agents();

  const auto t0 = std::chrono::steady_clock::now();
  FormationPlan plan;
  plan.t_start = request.t_start;
  std::vector<Eigen::Vector3d> starts_p;
  for (const AgentStartState& s : request.starts) starts_p.push_back(s.p_W);
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : starts_p) center += p;
  center /= num_agents;
  // Hard clearance: one agent's; more is preferred (see FrontEndParams).
  const double preferred = PreferredClearance(request.formation, params.front_end);
  const double inflation = params.front_end.agent_clearance;
  FrontEndParams front_end = params.front_end;
  front_end.boundary_margin += FormationRadius(request.formation);
  FindCenterPath(map, center, request.goal_W, inflation, preferred, front_end, &plan.front_end,
                 &request.prior_center_path);
  if (plan.front_end.status == FrontEndStatus::kNoPath && params.fallback_inflation < inflation) {
    // A pocket even one agent cannot leave at that clearance: search again with the narrower
    // fallback (the back end keeps the agents off the trunks).
    FindCenterPath(map, center, request.goal_W, params.fallback_inflation, preferred, front_end,
                   &plan.front_end, &request.prior_center_path);
  }
  if (plan.front_end.status != FrontEndStatus::kOk) {
    plan.status = FromFrontEnd(plan.front_end.status);
    plan.front_end_ms = MsSince(t0);
    return plan;
  }
  if (rng != nullptr && params.perturbation_stddev > 0.0) {
    canopy::Rng local = canopy::Rng::ForStream(rng->NextU64(), request.planner_id);
    PerturbTurningPoints(map, params.perturbation_stddev, &local, &plan.front_end);
  }
  PlaceAgentPaths(map, request.formation, starts_p, params.front_end, &plan.front_end);
  plan.front_end_ms = MsSince(t0);

  // Common time allocation: one trapezoidal speed profile along the waypoints (from the
  // formation's start speed up to cruise_speed and down to rest at the horizon, at half the
  // acceleration limit), over each piece's longest agent leg.
  const auto t1 = std::chrono::steady_clock::now();
  const FrontEndResult& fe = plan.front_end;
  const size_t num_wp = fe.waypoints.size();
  std::vector<Eigen::Matrix3Xd> waypoints(num_agents, Eigen::Matrix3Xd(3, num_wp));
  for (int i = 0; i < num_agents; ++i) {
    for (size_t k = 0; k < num_wp; ++k) {
      waypoints[i].col(static_cast<Eigen::Index>(k)) = fe.agent_paths[i][k];
    }
  }
  std::vector<double> piece_length(num_wp - 1, 0.0);
  for (size_t k = 0; k + 1 < num_wp; ++k) {
    for (int i = 0; i < num_agents; ++i) {
      piece_length[k] =
          std::max(piece_length[k], (waypoints[i].col(k + 1) - waypoints[i].col(k)).norm());
    }
  }
  Eigen::Vector3d start_velocity = Eigen::Vector3d::Zero();
  for (const AgentStartState& s : request.starts) start_velocity += s.v_W / num_agents;
  // A plan must keep min_clearance, except that a formation that already starts closer than
  // that (after braking next to a trunk) may leave as long as it gets no closer; without this,
  // a swarm stopped within min_clearance could never plan again.
  double start_clearance = std::numeric_limits<double>::infinity();
  for (const AgentStartState& s : request.starts) {
    start_clearance = std::min(start_clearance, map.Distance(s.p_W));
  }
  const double required_clearance =
      std::max(0.0, std::min(params.min_clearance, start_clearance - kStartClearanceSlack));
  std::vector<Eigen::Vector3d> end_points;
  for (int i = 0; i < num_agents; ++i) end_points.push_back(plan.front_end.agent_paths[i].back());

  // One solve at a cruise speed: time allocation, polynomials, fit, optimisation with retries.
  // Returns false when the optimiser gave no finite result.
  ControlPoints q;
  FormationCostProblem problem;
  auto solve = [&](double cruise_speed) {
    std::vector<double> durations =
        AllocateProfileTimes(piece_length, start_velocity.norm(), cruise_speed,
                             0.5 * params.max_acceleration, kMinPieceDuration);
    double total_duration = 0.0;
    for (double d : durations) total_duration += d;
    if (total_duration < params.min_segment_duration) {
      for (double& d : durations) d *= params.min_segment_duration / total_duration;
    }
    // Stretch the segments where any agent's polynomial grossly exceeds the limits (the start
    // velocity may point away from the path; a squeeze into a column moves agents sideways),
    // each by its own ratio, so the rest of the flight keeps its speed.
    std::vector<MinAccelPolynomial> polys;
    for (int round = 0; round < kMaxTimeScalingRounds; ++round) {
      polys.clear();
      std::vector<double> ratios(durations.size(), 0.0);
      for (int i = 0; i < num_agents; ++i) {
        const AgentStartState& s = request.starts[i];
        polys.push_back(SolveMinAccelPolynomial(waypoints[i], durations, s.v_W, s.a_W));
        AccumulateSegmentLimitRatios(polys.back(), params, &ratios);
      }
      bool stretched = false;
      for (size_t k = 0; k < durations.size(); ++k) {
        if (ratios[k] > kTimeScalingThreshold) {
          durations[k] *= std::min(ratios[k], 2.0);
          stretched = true;
        }
      }
      if (!stretched) break;
    }
    q.clear();
    double dt = params.dt;
    for (int i = 0; i < num_agents; ++i) {
      const AgentStartState& s = request.starts[i];
      const UniformBspline fit = FitUniformBspline(polys[i], params.dt, s.p_W, s.v_W, s.a_W,
                                                   params.fit_samples_per_interval);
      dt = fit.dt();
      q.push_back(fit.control_points());
    }
    problem = MakeCostProblem(map, request.formation, params, dt, end_points);
    problem.formation_point_weights =
        SqueezeWeights(fe.waypoint_squeezes, durations, dt, static_cast<int>(q.front().cols()),
                       params.column_formation_weight);
    FormationCostWeights weights = params.weights;
    for (int attempt = 0; attempt <= params.max_retries; ++attempt) {
      const OptimizerResult r = OptimizeFormation(problem, weights, params.lbfgs, &q);
      plan.optimizer_status = r.status;
      plan.num_evaluations += r.num_evaluations;
      if (!std::isfinite(r.cost)) return false;
      plan.trajectories.clear();
      for (int i = 0; i < num_agents; ++i) plan.trajectories.emplace_back(q[i], dt);
      SampleSafety(map, plan.trajectories, params.safety_samples_per_interval,
                   &plan.min_clearance, &plan.min_separation, &plan.peak_speed,
                   &plan.peak_acceleration);
      const bool clear_ok = plan.min_clearance >= required_clearance;
      const bool separation_ok = plan.min_separation >= params.min_separation;
      const bool dynamics_ok = DynamicsOk(plan, params);
      if (clear_ok && separation_ok && dynamics_ok) break;
      if (attempt == params.max_retries) break;
      ++plan.num_retries;
      if (!clear_ok) weights.obstacle *= params.retry_weight_growth;
      if (!separation_ok) weights.reciprocal *= params.retry_weight_growth;
      if (!dynamics_ok) weights.feasibility *= params.retry_weight_growth;
    }
    return true;
  };
  auto safe = [&] {
    return plan.min_clearance >= required_clearance &&
           plan.min_separation >= params.min_separation && DynamicsOk(plan, params);
  };
  bool finite = solve(params.cruise_speed);
  if (!(finite && safe()) && params.slow_retry_factor < 1.0) {
    // Unsafe at cruise speed (typically: squeezing into a column from a hover right before a
    // narrow gap): once more with a slower allocation, which gives the agents time to line up.
    ++plan.num_retries;
    finite = solve(params.slow_retry_factor * params.cruise_speed);
  }
  if (!finite) {
    plan.status = PlanStatus::kOptimizerFailed;
    plan.trajectories.clear();
    plan.back_end_ms = MsSince(t1);
    return plan;
  }
  plan.cost = EvaluateFormationCost(problem, params.weights, q, nullptr, &plan.breakdown);
  plan.status = safe() ? PlanStatus::kOk : PlanStatus::kUnsafe;
  plan.back_end_ms = MsSince(t1);
  return plan;
}

}  // namespace canopy::planner::formation
