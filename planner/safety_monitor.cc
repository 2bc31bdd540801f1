#include "planner/safety_monitor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::planner {
namespace {

constexpr double kStopSampleStep = 0.05;   // s between samples of the emergency check
constexpr double kBrakeSampleStep = 0.05;  // s between samples of the tick's check
// m an agent inside stop_clearance may start below its own clearance: the planner's start slack
// (6 cm, on the ESDF) plus the difference between the ESDF and the distance to the nearest
// occupied cell centre, so that a plan the planner accepted next to a trunk is not stopped at
// once.
constexpr double kStopSlack = 0.1;

}  // namespace

void SafetyParams::Validate() const {
  if (!(stop_clearance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams.safety: stop_clearance must be >= 0");
  }
  if (!(stop_horizon > 0.0)) {
    throw std::invalid_argument("AutopilotParams.safety: stop_horizon must be > 0");
  }
  if (!(brake_clearance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams.safety: brake_clearance must be >= 0");
  }
  if (!(brake_acceleration > 0.0) || !std::isfinite(brake_acceleration)) {
    throw std::invalid_argument("AutopilotParams.safety: brake_acceleration = " +
                                std::to_string(brake_acceleration) + " must be > 0");
  }
}

SafetyMonitor::SafetyMonitor(const SafetyParams& params, double lead_time,
                             const formation::FormationPlannerParams& planner)
    : params_(params), lead_time_(lead_time), planner_(planner) {}

bool SafetyMonitor::FlownPlanBlocked(const PlanSchedule& schedule,
                                     const mapping::OccupancyGrid& grid, double t) const {
  // A brake scheduled for later (a consensus stop) does not keep an obstacle from braking now.
  if (params_.stop_clearance <= 0.0 || (braking_ && t >= stop_time_) || !schedule.PlanAt(t)) {
    return false;
  }
  // The planner's clearance rule with stop_clearance as its minimum: an agent already closer
  // (leaving a trunk the swarm braked next to) must move away at the escape rate.
  formation::ClearanceRule rule = planner_.clearance;
  rule.min_clearance = params_.stop_clearance;
  rule.start_slack = kStopSlack;
  const double cap = params_.stop_clearance;
  for (int j = 0; j < schedule.num_agents(); ++j) {
    const double now =
        grid.OccupiedDistance(schedule.AgentReference(j, t).p_W, cap + kStopSlack);
    for (double tau = kStopSampleStep; tau <= params_.stop_horizon + 1e-9;
         tau += kStopSampleStep) {
      const double d = grid.OccupiedDistance(schedule.AgentReference(j, t + tau).p_W, cap);
      if (d < rule.Required(now, tau)) return true;
    }
  }
  return false;
}

bool SafetyMonitor::FlownPlanUnsafe(const PlanSchedule& schedule, const mapping::Esdf& esdf,
                                    double t) const {
  const SwarmPlan* plan = schedule.PlanAt(t);
  if (!plan) return false;
  for (const formation::UniformBspline& s : plan->trajectories) {
    for (double tau = std::max(0.0, t - plan->t_start); tau <= s.duration();
         tau += kBrakeSampleStep) {
      const Eigen::Vector3d p = s.Position(tau);
      if (esdf.InMap(p) && esdf.Distance(p) < params_.brake_clearance) return true;
    }
  }
  return false;
}

std::optional<SwarmPlan> SafetyMonitor::Brake(const PlanSchedule& schedule, double t_stop,
                                              double t, std::uint32_t tick,
                                              std::uint32_t sender) const {
  CANOPY_REQUIRE(t >= t_stop, "the brake starts before the stop");
  const SwarmPlan* flown = schedule.PlanBefore(t_stop);
  if (!flown) return std::nullopt;
  // A brake already: kept, unless this stop is earlier (the earliest stop wins, so that UAVs
  // that stopped on their own before hearing each other end up on one brake).
  if (flown->brake && !(t < flown->brake->t0)) return *flown;
  SwarmPlan plan = *flown;
  plan.brake.reset();
  double tau, d1, d2, d3;
  plan.PlanTime(t, &tau, &d1, &d2, &d3);
  // The warp's deceleration peaks at 1.5 |p'(tau)| / T: T from the fastest agent over the plan
  // time the brake covers (tau .. tau + T / 2; T grows with the speed, so twice).
  double duration = planner_.min_segment_duration;
  for (int round = 0; round < 2; ++round) {
    double speed = 0.0;
    for (const formation::UniformBspline& s : plan.trajectories) {
      for (double at = tau; at <= tau + 0.5 * duration + 1e-9; at += kBrakeSampleStep) {
        speed = std::max(speed, s.Velocity(std::min(at, s.duration())).norm());
      }
    }
    duration = std::max(duration, 1.5 * speed / params_.brake_acceleration);
  }
  plan.brake = BrakeWarp{t, tau, duration};
  plan.tick = tick;
  plan.sender = sender;
  plan.cost = std::numeric_limits<double>::infinity();
  return plan;
}

void SafetyMonitor::OnStop(double t_stop, double t_brake) {
  if (braking_) {
    stop_plan_time_ = std::min(stop_plan_time_, t_stop);
    stop_time_ = std::min(stop_time_, t_brake);
  } else {
    stop_plan_time_ = t_stop;
    stop_time_ = t_brake;
  }
  braking_ = true;
  latest_stop_time_ = std::max(latest_stop_time_, t_brake);
}

bool SafetyMonitor::MayAdopt(double t_plan) const {
  return latest_stop_time_ < t_plan - 2.0 * lead_time_;
}

}  // namespace canopy::planner
