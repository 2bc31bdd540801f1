#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "planner/formation/formation_planner.h"
#include "planner/mapping/esdf.h"
#include "planner/mapping/occupancy_grid.h"
#include "planner/plan_schedule.h"

namespace canopy::planner {

/// What the safety monitor needs of AutopilotParams.
struct SafetyParams {
  double stop_clearance = 0.3;   ///< See AutopilotParams::stop_clearance, m (0: off).
  double stop_horizon = 1.0;     ///< See AutopilotParams::stop_horizon, s.
  double brake_clearance = 0.35; ///< See AutopilotParams::brake_clearance, m.
  double lead_time = 0.25;       ///< See AutopilotParams::lead_time, s.
  double brake_acceleration = 6.0;  ///< See AutopilotParams::brake_acceleration, m/s^2.
  formation::FormationPlannerParams planner;  ///< Limits of the brake.
};

/// One UAV's safety monitor over the swarm plan it flies, the one home of the emergency logic:
/// between planning ticks it watches the flown plan on the map as the map grows (and stops the
/// whole swarm when an obstacle appears in its way), at a tick without a safe candidate it
/// judges whether the flown plan is still safe (else the swarm brakes), and it makes the brake.
/// Every UAV that holds the same plan and hears the same stop decides alike.
class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyParams& params);

  /// Between ticks: an agent's flown trajectory within stop_horizon of t comes closer than
  /// stop_clearance to an occupied cell of `grid` (an agent already inside stop_clearance must
  /// move away as the planner's ClearanceRule demands, from its own clearance less a slack).
  /// False once a brake has begun, or without a plan or a stop clearance.
  bool FlownPlanBlocked(const PlanSchedule& schedule, const mapping::OccupancyGrid& grid,
                        double t) const;
  /// At a tick without a candidate: the plan flown from t on comes closer than brake_clearance
  /// to an obstacle of `esdf`.
  bool FlownPlanUnsafe(const PlanSchedule& schedule, const mapping::Esdf& esdf, double t) const;

  /// The brake from time t: the plan flown just before t (PlanSchedule::PlanBefore: a plan
  /// adopted to start at t is overridden), slowed down along its own paths to rest
  /// (BrakeWarp), with a duration that keeps the deceleration within brake_acceleration. The
  /// plan itself when it is a brake already from t or earlier (a brake from later is redone
  /// from t); empty without a plan (the swarm hovers).
  std::optional<SwarmPlan> Brake(const PlanSchedule& schedule, double t, std::uint32_t tick,
                                 std::uint32_t sender) const {
    return Brake(schedule, t, t, tick, sender);
  }
  /// As above, but the brake of the plan flown just before t starts at t_brake (>= t; the plan
  /// is flown unchanged until then).
  std::optional<SwarmPlan> Brake(const PlanSchedule& schedule, double t, double t_brake,
                                 std::uint32_t tick, std::uint32_t sender) const;

  /// An emergency stop along the plan flown before t_stop, whose brake starts at t_brake.
  void OnStop(double t_stop, double t_brake);
  /// A candidate was adopted: braking ends.
  void OnAdopt() { braking_ = false; }

  /// Whether a tick whose plans start at t_plan may adopt a candidate: no emergency stop since
  /// t_plan - 2 lead_time (its candidates may start from states of the plan that was stopped;
  /// the stop message may have reached the others after they sent their start states).
  bool MayAdopt(double t_plan) const;
  bool braking() const { return braking_; }
  /// Brake start of the last emergency stop (-infinity before the first), s.
  double stop_time() const { return stop_time_; }
  /// Its stop time: the plan in force before it is the one braked, s.
  double stop_plan_time() const { return stop_plan_time_; }

 private:
  SafetyParams params_;
  bool braking_ = false;
  double stop_time_ = -std::numeric_limits<double>::infinity();  ///< Last brake start, s.
  double stop_plan_time_ = -std::numeric_limits<double>::infinity();
};

}  // namespace canopy::planner
