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
  if (!(clearance.min_clearance >= 0.0)) fail("clearance.min_clearance", clearance.min_clearance);
  if (!(clearance.start_slack >= 0.0)) fail("clearance.start_slack", clearance.start_slack);
  if (!(clearance.escape_rate > 0.0)) fail("clearance.escape_rate", clearance.escape_rate);
  if (!(clearance.escape_acceleration > 0.0)) {
    fail("clearance.escape_acceleration", clearance.escape_acceleration);
  }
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

double ClearanceRule::Required(double start_clearance, double t) const {
  // Distance of an escape from rest: accelerating to escape_rate, then at escape_rate.
  const double t_ramp = escape_rate / escape_acceleration;
  const double escape = t < t_ramp ? 0.5 * escape_acceleration * t * t
                                   : escape_rate * (t - 0.5 * t_ramp);
  return std::max(0.0, std::min(min_clearance, start_clearance - start_slack + escape));
}

SafetySample SampleSafety(const DistanceField& map, const std::vector<UniformBspline>& trajectories,
                          int samples_per_interval, const ClearanceRule* rule) {
  CANOPY_REQUIRE(!trajectories.empty() && samples_per_interval >= 1,
                 "need trajectories and samples_per_interval >= 1");
  const UniformBspline& first = trajectories.front();
  const int num_samples = (first.num_control_points() - 3) * samples_per_interval + 1;
  SafetySample out;
  out.min_clearance = std::numeric_limits<double>::infinity();
  out.min_separation = std::numeric_limits<double>::infinity();
  out.clearance_margin = std::numeric_limits<double>::infinity();
  std::vector<double> start_clearance(trajectories.size());
  for (size_t i = 0; i < trajectories.size(); ++i) {
    start_clearance[i] = map.Distance(trajectories[i].Position(0.0));
  }
  std::vector<Eigen::Vector3d> p(trajectories.size());
  double tightest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < num_samples; ++k) {
    const double t = first.duration() * k / std::max(1, num_samples - 1);
    for (size_t i = 0; i < trajectories.size(); ++i) {
      p[i] = trajectories[i].Position(t);
      const double d = map.Distance(p[i]);
      const double margin = rule != nullptr ? d - rule->Required(start_clearance[i], t) : d;
      if (margin < tightest) {
        tightest = margin;
        out.tightest_point = p[i];
      }
      out.min_clearance = std::min(out.min_clearance, d);
      if (rule != nullptr) out.clearance_margin = std::min(out.clearance_margin, margin);
      out.peak_speed = std::max(out.peak_speed, trajectories[i].Velocity(t).norm());
      out.peak_acceleration =
          std::max(out.peak_acceleration, trajectories[i].Acceleration(t).norm());
    }
    for (size_t a = 0; a < p.size(); ++a) {
      for (size_t b = a + 1; b < p.size(); ++b) {
        out.min_separation = std::min(out.min_separation, (p[a] - p[b]).norm());
      }
    }
  }
  return out;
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

namespace {

// The front end of a solve: the centre path (with the narrower fallback inflation when a pocket
// lets not even one agent out), the seeded perturbation of its turning points, and every agent's
// path through its slots. Sets plan->front_end and, when it fails, plan->status.
bool RunFrontEnd(const FormationPlanRequest& request, const FormationPlannerParams& params,
                 canopy::Rng* rng, FormationPlan* plan) {
  const DistanceField& map = *request.map;
  std::vector<Eigen::Vector3d> starts_p;
  for (const AgentStartState& s : request.starts) starts_p.push_back(s.p_W);
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : starts_p) center += p;
  center /= request.formation.num_agents();
  // Hard clearance: one agent's, or with request.column_clearance first one agent's beside the
  // narrowest column the swarm can squeeze into; more is preferred (see FrontEndParams). Where
  // no such way leads on, the search falls back to one agent's clearance, then to
  // fallback_inflation.
  const double preferred = PreferredClearance(request.formation, params.front_end);
  const double inflation = params.front_end.agent_clearance;
  FrontEndParams front_end = params.front_end;
  front_end.boundary_margin += FormationRadius(request.formation);
  const double column_half_width =
      request.column_clearance
          ? NarrowestColumnHalfWidth(request.formation.num_agents(), params.front_end)
          : 0.0;
  if (column_half_width > 0.0) {
    FindCenterPath(map, center, request.goal_W, inflation + column_half_width, preferred, front_end,
                   &plan->front_end, &request.prior_center_path);
  }
  if (column_half_width <= 0.0 || plan->front_end.status != FrontEndStatus::kOk) {
    FindCenterPath(map, center, request.goal_W, inflation, preferred, front_end, &plan->front_end,
                   &request.prior_center_path);
  }
  if (plan->front_end.status == FrontEndStatus::kNoPath && params.fallback_inflation < inflation) {
    FindCenterPath(map, center, request.goal_W, params.fallback_inflation, preferred, front_end,
                   &plan->front_end, &request.prior_center_path);
  }
  if (plan->front_end.status != FrontEndStatus::kOk) {
    plan->status = FromFrontEnd(plan->front_end.status);
    return false;
  }
  if (rng != nullptr && params.perturbation_stddev > 0.0) {
    canopy::Rng local = canopy::Rng::ForStream(rng->NextU64(), request.planner_id);
    PerturbTurningPoints(map, params.perturbation_stddev, &local, &plan->front_end);
  }
  PlaceAgentPaths(map, request.formation, starts_p, params.front_end, &plan->front_end);
  return true;
}

// What every solve of a request shares: each agent's waypoints, the length each piece is timed
// by, the formation's start speed and the end points of J_e.
struct SolveSetup {
  std::vector<Eigen::Matrix3Xd> waypoints;
  std::vector<double> piece_length;
  double start_speed = 0.0;
  std::vector<Eigen::Vector3d> end_points;
};

SolveSetup MakeSolveSetup(const FormationPlanRequest& request, const FormationPlannerParams& params,
                          const FrontEndResult& fe) {
  const int num_agents = request.formation.num_agents();
  const size_t num_wp = fe.waypoints.size();
  SolveSetup setup;
  setup.waypoints.assign(static_cast<size_t>(num_agents), Eigen::Matrix3Xd(3, num_wp));
  for (int i = 0; i < num_agents; ++i) {
    for (size_t k = 0; k < num_wp; ++k) {
      setup.waypoints[i].col(static_cast<Eigen::Index>(k)) = fe.agent_paths[i][k];
    }
    setup.end_points.push_back(fe.agent_paths[i].back());
  }
  // The formation's centre is to fly each piece at cruise speed; an agent that has more ground
  // to cover (it moves to its slot, or the formation turns about it) may fly faster, up to
  // max_velocity on its straight leg. So each piece is as long as its centroid leg or its longest
  // agent leg scaled by cruise_speed / max_velocity, whichever is longer.
  const double agent_scale = params.cruise_speed / params.max_velocity;
  setup.piece_length.assign(num_wp - 1, 0.0);
  for (size_t k = 0; k + 1 < num_wp; ++k) {
    Eigen::Vector3d centroid_leg = Eigen::Vector3d::Zero();
    double longest_leg = 0.0;
    for (int i = 0; i < num_agents; ++i) {
      const Eigen::Vector3d leg = setup.waypoints[i].col(k + 1) - setup.waypoints[i].col(k);
      centroid_leg += leg / num_agents;
      longest_leg = std::max(longest_leg, leg.norm());
    }
    setup.piece_length[k] = std::max(centroid_leg.norm(), agent_scale * longest_leg);
  }
  Eigen::Vector3d start_velocity = Eigen::Vector3d::Zero();
  for (const AgentStartState& s : request.starts) start_velocity += s.v_W / num_agents;
  setup.start_speed = start_velocity.norm();
  return setup;
}

// Common time allocation at a cruise speed: one trapezoidal speed profile along the waypoints
// (from the formation's start speed up to cruise_speed and down to rest at the horizon, at half
// the acceleration limit) over each piece's timed length (MakeSolveSetup); then the segments
// where any agent's polynomial grossly exceeds the limits (the start velocity may point away
// from the path; a squeeze into a column moves agents sideways) are stretched, each by its own
// ratio, so the rest of the flight keeps its speed. Returns the durations and every agent's
// polynomial.
std::vector<double> AllocateTimes(const FormationPlanRequest& request, const SolveSetup& setup,
                                  const FormationPlannerParams& params, double cruise_speed,
                                  std::vector<MinAccelPolynomial>* polys) {
  std::vector<double> durations = AllocateProfileTimes(
      setup.piece_length, setup.start_speed, cruise_speed, 0.5 * params.max_acceleration,
      kMinPieceDuration);
  double total_duration = 0.0;
  for (double d : durations) total_duration += d;
  if (total_duration < params.min_segment_duration) {
    for (double& d : durations) d *= params.min_segment_duration / total_duration;
  }
  for (int round = 0; round < kMaxTimeScalingRounds; ++round) {
    polys->clear();
    std::vector<double> ratios(durations.size(), 0.0);
    for (size_t i = 0; i < request.starts.size(); ++i) {
      const AgentStartState& s = request.starts[i];
      polys->push_back(SolveMinAccelPolynomial(setup.waypoints[i], durations, s.v_W, s.a_W));
      AccumulateSegmentLimitRatios(polys->back(), params, &ratios);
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
  return durations;
}

// The plan's safety figures against `rule`; true when it is safe.
bool CheckSafety(const DistanceField& map, const FormationPlannerParams& params,
                 const ClearanceRule& rule, FormationPlan* plan) {
  const SafetySample s =
      SampleSafety(map, plan->trajectories, params.safety_samples_per_interval, &rule);
  plan->min_clearance = s.min_clearance;
  plan->min_separation = s.min_separation;
  plan->peak_speed = s.peak_speed;
  plan->peak_acceleration = s.peak_acceleration;
  plan->clearance_margin = s.clearance_margin;
  plan->tightest_point = s.tightest_point;
  return s.clearance_margin >= 0.0 && s.min_separation >= params.min_separation &&
         DynamicsOk(*plan, params);
}

// One solve at a cruise speed: time allocation, polynomials, fit, optimisation with retries
// that raise the weight of the violated term. False when the optimiser gave no finite result;
// else *q, *problem and plan->trajectories hold the last result.
bool SolveAtSpeed(const FormationPlanRequest& request, const FormationPlannerParams& params,
                  const SolveSetup& setup, const ClearanceRule& rule, double cruise_speed,
                  FormationPlan* plan, ControlPoints* q, FormationCostProblem* problem) {
  const DistanceField& map = *request.map;
  std::vector<MinAccelPolynomial> polys;
  const std::vector<double> durations = AllocateTimes(request, setup, params, cruise_speed, &polys);
  q->clear();
  double dt = params.dt;
  for (size_t i = 0; i < request.starts.size(); ++i) {
    const AgentStartState& s = request.starts[i];
    const UniformBspline fit = FitUniformBspline(polys[i], params.dt, s.p_W, s.v_W, s.a_W,
                                                 params.fit_samples_per_interval);
    dt = fit.dt();
    q->push_back(fit.control_points());
  }
  *problem = MakeCostProblem(map, request.formation, params, dt, setup.end_points);
  problem->formation_point_weights =
      SqueezeWeights(plan->front_end.waypoint_squeezes, durations, dt,
                     static_cast<int>(q->front().cols()), params.column_formation_weight);
  FormationCostWeights weights = params.weights;
  for (int attempt = 0; attempt <= params.max_retries; ++attempt) {
    const OptimizerResult r = OptimizeFormation(*problem, weights, params.lbfgs, q);
    plan->optimizer_status = r.status;
    plan->num_evaluations += r.num_evaluations;
    if (!std::isfinite(r.cost)) return false;
    plan->trajectories.clear();
    for (const Eigen::Matrix3Xd& qi : *q) plan->trajectories.emplace_back(qi, dt);
    if (CheckSafety(map, params, rule, plan) || attempt == params.max_retries) break;
    ++plan->num_retries;
    if (plan->clearance_margin < 0.0) weights.obstacle *= params.retry_weight_growth;
    if (plan->min_separation < params.min_separation) {
      weights.reciprocal *= params.retry_weight_growth;
    }
    if (!DynamicsOk(*plan, params)) weights.feasibility *= params.retry_weight_growth;
  }
  return true;
}

}  // namespace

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

  const auto t0 = std::chrono::steady_clock::now();
  FormationPlan plan;
  plan.t_start = request.t_start;
  const bool front_end_ok = RunFrontEnd(request, params, rng, &plan);
  plan.front_end_ms = MsSince(t0);
  if (!front_end_ok) return plan;

  const auto t1 = std::chrono::steady_clock::now();
  const SolveSetup setup = MakeSolveSetup(request, params, plan.front_end);
  const ClearanceRule& rule = params.clearance;
  ControlPoints q;
  FormationCostProblem problem;
  bool finite = false;
  bool safe = false;
  auto solve = [&](const SolveSetup& attempt, double speed) {
    finite = SolveAtSpeed(request, params, attempt, rule, speed, &plan, &q, &problem);
    safe = finite && CheckSafety(*request.map, params, rule, &plan);
  };
  // Unsafe at cruise speed (typically: squeezing into a column from a hover right before a
  // narrow gap): once more with a slower allocation, which gives the agents time to line up.
  std::vector<double> speeds = {params.cruise_speed};
  if (params.slow_retry_factor < 1.0 && request.full_cascade) {
    speeds.push_back(params.slow_retry_factor * params.cruise_speed);
  }
  solve(setup, speeds[0]);
  for (size_t k = 1; k < speeds.size() && !safe; ++k) {
    ++plan.num_retries;
    solve(setup, speeds[k]);
  }
  if (!safe && request.full_cascade) {
    // Still unsafe: an agent's straight leg to its slot may run through a trunk, from where the
    // distance gradient can keep its trajectory inside or push it out on the wrong side. The
    // same slots once more, with such legs routed round by A* (at the same speeds).
    FrontEndResult routed = plan.front_end;
    if (RouteBlockedLegs(*request.map, params.front_end, &routed)) {
      plan.front_end = std::move(routed);
      const SolveSetup routed_setup = MakeSolveSetup(request, params, plan.front_end);
      for (size_t k = 0; k < speeds.size() && !safe; ++k) {
        ++plan.num_retries;
        solve(routed_setup, speeds[k]);
      }
    }
  }
  if (!finite) {
    plan.status = PlanStatus::kOptimizerFailed;
    plan.trajectories.clear();
    plan.back_end_ms = MsSince(t1);
    return plan;
  }
  plan.cost = EvaluateFormationCost(problem, params.weights, q, nullptr, &plan.breakdown);
  plan.status =
      CheckSafety(*request.map, params, rule, &plan) ? PlanStatus::kOk : PlanStatus::kUnsafe;
  plan.back_end_ms = MsSince(t1);
  return plan;
}

}  // namespace canopy::planner::formation
