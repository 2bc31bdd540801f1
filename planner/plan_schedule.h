#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "planner/active_sensing/yaw_plan.h"
#include "planner/formation/formation_planner.h"
#include "planner/formation/uniform_bspline.h"

namespace canopy::planner {

/// Setpoint for the vehicle's tracking controller (flat outputs), W.
struct TrackingReference {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d j_W = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  double yaw_rate = 0.0;
};

/// A brake along a plan's own paths: from time t0 on, the plan's time runs as
/// tau(t) = tau0 + T s(u), u = (t - t0) / T, with s(u) = u - u^3 + u^4 / 2 (s' = 1 - 3u^2 + 2u^3
/// falls smoothly from full speed to rest, s'' vanishes at both ends), so every agent stops on
/// its planned path at tau0 + T / 2, and all agents share the one time warp: at every instant
/// the swarm is where the plan had it at one plan time, so its separations are the plan's.
struct BrakeWarp {
  double t0 = 0.0;        ///< When the brake starts, s.
  double tau0 = 0.0;      ///< Plan time (since t_start) at t0, s.
  double duration = 0.0;  ///< T, s, > 0.
};

/// Trajectories of all agents that a UAV flies by: an adopted candidate, or a brake along one.
struct SwarmPlan {
  std::vector<formation::UniformBspline> trajectories;  ///< One per agent.
  double t_start = 0.0;    ///< Absolute time of spline time 0, s.
  std::uint32_t tick = 0;  ///< Planning tick it belongs to.
  std::uint32_t sender = 0;
  double cost = 0.0;       ///< Its STGO cost; +infinity for a brake.
  std::optional<BrakeWarp> brake;  ///< Set when the plan is flown as a brake.
  /// Plan time of `t`, and its first three derivatives with respect to t.
  void PlanTime(double t, double* tau, double* d1, double* d2, double* d3) const;
};

/// The plans one UAV holds, as a value: the swarm plan and the yaw plan being flown, and the
/// next ones, which take over at their start time. Before the first plan every agent hovers at
/// its start.
class PlanSchedule {
 public:
  PlanSchedule(std::vector<Eigen::Vector3d> hover_W, double start_yaw);

  /// The plan in force at time t (the pending one once its start time has come); null before
  /// the first.
  const SwarmPlan* PlanAt(double t) const;
  /// The plan in force just before time t: as PlanAt, except that a plan starting at t or
  /// later does not count (a stop at t overrides a plan adopted for t, also when the stop is
  /// heard after that plan took over: then the plan it replaced is returned).
  const SwarmPlan* PlanBefore(double t) const;
  /// Reference of `agent` at time t under PlanAt(t) (the hover before the first plan; the end
  /// point at rest after the plan's end). The yaw is not set (see Yaw).
  TrackingReference AgentReference(int agent, double t) const;
  /// Position, velocity and acceleration of `agent` at t under PlanAt(t).
  formation::AgentStartState AgentState(int agent, double t) const;
  /// Every agent's state at t.
  std::vector<formation::AgentStartState> AgentStates(double t) const;
  /// Formation centre of PlanAt(t) from t to its end, every `step` s (empty before the first).
  std::vector<Eigen::Vector3d> CenterPath(double t, double step) const;

  /// `plan` takes over at its t_start (replaces any pending one).
  void SetPending(SwarmPlan plan);
  /// `plan` is in force at once; a pending plan is dropped. The plan the active one took over
  /// from is kept when `plan` starts when the active one did (a brake of it).
  void Replace(SwarmPlan plan);
  /// Makes the pending plans whose start time has come the active ones.
  void Advance(double t);

  /// The yaw plan takes over at its first time.
  void SetPendingYaw(active_sensing::YawPlan plan);
  /// The newest yaw plan held (pending, else active; null before the first).
  const active_sensing::YawPlan* LatestYaw() const;
  /// Yaw of `agent` at t under the newest yaw plan (the start yaw before the first).
  double LatestYawAt(int agent, double t) const;
  /// Planned yaw of `agent` at t under the active yaw plan, and its slope over the next
  /// millisecond limited to max_yaw_rate (0 before the first plan).
  void Yaw(int agent, double t, double max_yaw_rate, double* yaw, double* yaw_rate) const;

  int num_agents() const { return static_cast<int>(hover_W_.size()); }

 private:
  std::vector<Eigen::Vector3d> hover_W_;
  double start_yaw_;
  std::optional<SwarmPlan> active_, pending_;
  std::optional<SwarmPlan> previous_;  ///< The plan the active one took over from (Advance).
  std::optional<active_sensing::YawPlan> active_yaw_, pending_yaw_;
};

}  // namespace canopy::planner
