#include "planner/plan_schedule.h"

#include <algorithm>

#include "common/angles.h"
#include "common/check.h"

namespace canopy::planner {
namespace {

// Step of the one-sided difference that gives the yaw plan's slope, s.
constexpr double kYawRateStep = 1e-3;

}  // namespace

void SwarmPlan::PlanTime(double t, double* tau, double* d1, double* d2, double* d3) const {
  if (!brake || t < brake->t0) {
    *tau = std::max(0.0, t - t_start);
    *d1 = t >= t_start ? 1.0 : 0.0;
    *d2 = *d3 = 0.0;
    return;
  }
  const double T = brake->duration;
  const double u = std::min(1.0, (t - brake->t0) / T);
  *tau = brake->tau0 + T * (u - u * u * u + 0.5 * u * u * u * u);
  if (u >= 1.0) {
    *d1 = *d2 = *d3 = 0.0;
    return;
  }
  *d1 = 1.0 - 3.0 * u * u + 2.0 * u * u * u;
  *d2 = (-6.0 * u + 6.0 * u * u) / T;
  *d3 = (-6.0 + 12.0 * u) / (T * T);
}

PlanSchedule::PlanSchedule(std::vector<Eigen::Vector3d> hover_W, double start_yaw)
    : hover_W_(std::move(hover_W)), start_yaw_(start_yaw) {
  CANOPY_REQUIRE(!hover_W_.empty(), "hover_W is empty");
}

const SwarmPlan* PlanSchedule::PlanAt(double t) const {
  if (pending_ && t >= pending_->t_start) return &*pending_;
  return active_ ? &*active_ : nullptr;
}

const SwarmPlan* PlanSchedule::PlanBefore(double t) const {
  if (pending_ && t > pending_->t_start) return &*pending_;
  if (active_ && previous_ && t <= active_->t_start) return &*previous_;
  return active_ ? &*active_ : nullptr;
}

TrackingReference PlanSchedule::AgentReference(int agent, double t) const {
  TrackingReference r;
  const SwarmPlan* plan = PlanAt(t);
  if (!plan) {
    r.p_W = hover_W_[static_cast<size_t>(agent)];
    r.yaw = start_yaw_;
    return r;
  }
  const formation::UniformBspline& s = plan->trajectories[static_cast<size_t>(agent)];
  if (!plan->brake) {
    const double tau = std::max(0.0, t - plan->t_start);
    if (tau >= s.duration()) {
      r.p_W = s.Position(s.duration());
    } else {
      r.p_W = s.Position(tau);
      r.v_W = s.Velocity(tau);
      r.a_W = s.Acceleration(tau);
      r.j_W = s.Jerk(tau);
    }
    return r;
  }
  double tau, d1, d2, d3;
  plan->PlanTime(t, &tau, &d1, &d2, &d3);
  if (tau >= s.duration()) {
    r.p_W = s.Position(s.duration());
    return r;
  }
  // The chain rule through the warp.
  const Eigen::Vector3d p1 = s.Velocity(tau), p2 = s.Acceleration(tau), p3 = s.Jerk(tau);
  r.p_W = s.Position(tau);
  r.v_W = p1 * d1;
  r.a_W = p2 * d1 * d1 + p1 * d2;
  r.j_W = p3 * d1 * d1 * d1 + 3.0 * p2 * d1 * d2 + p1 * d3;
  return r;
}

formation::AgentStartState PlanSchedule::AgentState(int agent, double t) const {
  const TrackingReference r = AgentReference(agent, t);
  return {r.p_W, r.v_W, r.a_W};
}

std::vector<formation::AgentStartState> PlanSchedule::AgentStates(double t) const {
  std::vector<formation::AgentStartState> states;
  for (int j = 0; j < num_agents(); ++j) states.push_back(AgentState(j, t));
  return states;
}

std::vector<Eigen::Vector3d> PlanSchedule::CenterPath(double t, double step) const {
  std::vector<Eigen::Vector3d> path;
  const SwarmPlan* plan = PlanAt(t);
  if (!plan || plan->trajectories.empty()) return path;
  double end = plan->trajectories.front().duration();
  double tau0, d1, d2, d3;
  plan->PlanTime(t, &tau0, &d1, &d2, &d3);
  if (plan->brake) end = std::min(end, plan->brake->tau0 + 0.5 * plan->brake->duration);
  for (double tau = tau0;; tau += step) {
    const double at = std::min(tau, end);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const formation::UniformBspline& s : plan->trajectories) c += s.Position(at);
    path.push_back(c / static_cast<double>(plan->trajectories.size()));
    if (at >= end) break;
  }
  return path;
}

void PlanSchedule::SetPending(SwarmPlan plan) { pending_ = std::move(plan); }

void PlanSchedule::Replace(SwarmPlan plan) {
  // A brake of the active plan took over from the same plan as that one did.
  if (!active_ || plan.t_start != active_->t_start) previous_.reset();
  active_ = std::move(plan);
  pending_.reset();
}

void PlanSchedule::Advance(double t) {
  if (pending_ && t >= pending_->t_start) {
    previous_ = std::move(active_);
    active_ = std::move(pending_);
    pending_.reset();
  }
  if (pending_yaw_ && !pending_yaw_->times.empty() && t >= pending_yaw_->times.front()) {
    active_yaw_ = std::move(pending_yaw_);
    pending_yaw_.reset();
  }
}

void PlanSchedule::SetPendingYaw(active_sensing::YawPlan plan) { pending_yaw_ = std::move(plan); }

const active_sensing::YawPlan* PlanSchedule::LatestYaw() const {
  return pending_yaw_ ? &*pending_yaw_ : (active_yaw_ ? &*active_yaw_ : nullptr);
}

double PlanSchedule::LatestYawAt(int agent, double t) const {
  const active_sensing::YawPlan* yaw = LatestYaw();
  return yaw ? active_sensing::InterpolateYaw(*yaw, agent, t) : WrapAngle(start_yaw_);
}

void PlanSchedule::Yaw(int agent, double t, double max_yaw_rate, double* yaw,
                       double* yaw_rate) const {
  *yaw = start_yaw_;
  *yaw_rate = 0.0;
  if (!active_yaw_ || active_yaw_->times.empty()) return;
  *yaw = active_sensing::InterpolateYaw(*active_yaw_, agent, t);
  // Slope of the piecewise-linear yaw plan, limited to what the airframe can follow.
  if (active_yaw_->times.size() >= 2) {
    const double ahead = active_sensing::InterpolateYaw(*active_yaw_, agent, t + kYawRateStep);
    *yaw_rate =
        std::clamp(WrapAngle(ahead - *yaw) / kYawRateStep, -max_yaw_rate, max_yaw_rate);
  }
}

}  // namespace canopy::planner
