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

/// The emergency logic's settings (AutopilotParams::safety).
struct SafetyParams {
  double stop_clearance = 0.3;    ///< Between ticks, at every own depth frame: an occupied cell
                                  ///< of the own map closer than this to any agent's flown
                                  ///< trajectory within stop_horizon stops the whole swarm (a
                                  ///< stop message; the next tick replans), m, >= 0 (0: off);
                                  ///< the vehicle's collision radius: a plan that would touch.
  double stop_horizon = 1.0;      ///< See stop_clearance, s, > 0.
  double brake_clearance = 0.35;  ///< Brake when the flown trajectory comes closer than this to
                                  ///< an obstacle of the own map, m, >= 0.
  double brake_acceleration = 6.0;  ///< Peak deceleration of a brake, m/s^2, > 0: an emergency
                                    ///< manoeuvre, twice the plans' max_acceleration (the 0.98 kg
                                    ///< airframe gives about 10 m/s^2 at its 0.8 rad tilt limit).
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// One UAV's safety monitor over the swarm plan it flies, the one home of the emergency logic:
/// between planning ticks it watches the flown plan on the map as the map grows (and stops the
/// whole swarm when an obstacle appears in its way), at a tick without a safe candidate it
/// judges whether the flown plan is still safe (else the swarm brakes), and it makes the brake.
/// Every UAV that holds the same plan and hears the same stop decides alike.
class SafetyMonitor {
 public:
  /// `lead_time`: AutopilotParams::lead_time, s; `planner`: the plans' limits (the brake's
  /// shortest duration, the clearance rule).
  SafetyMonitor(const SafetyParams& params, double lead_time,
                const formation::FormationPlannerParams& planner);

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

  /// An emergency stop along the plan flown before t_stop, whose brake starts at t_brake, own or
  /// heard. While braking, stops merge into one brake: the earliest stop time and the earliest
  /// brake start (whatever order they come in); a later stop leaves the brake as it is but still
  /// holds off adoption (MayAdopt), so that the UAV that sent it and the UAVs that heard it
  /// decide alike.
  void OnStop(double t_stop, double t_brake);
  /// A candidate was adopted: braking ends.
  void OnAdopt() { braking_ = false; }

  /// Whether a tick whose plans start at t_plan may adopt a candidate: no emergency stop heard
  /// or sent whose brake starts after t_plan - 2 lead_time (its candidates may start from states
  /// of the plan that was stopped; the stop message may have reached the others after they sent
  /// their start states).
  bool MayAdopt(double t_plan) const;
  bool braking() const { return braking_; }
  /// Brake start of the current brake (the earliest of its stops; -infinity before the first), s.
  double stop_time() const { return stop_time_; }
  /// Its stop time: the plan in force before it is the one braked, s.
  double stop_plan_time() const { return stop_plan_time_; }
  /// The latest brake start of any stop so far, the one MayAdopt waits out, s.
  double latest_stop_time() const { return latest_stop_time_; }

 private:
  SafetyParams params_;
  double lead_time_;
  formation::FormationPlannerParams planner_;
  bool braking_ = false;
  double stop_time_ = -std::numeric_limits<double>::infinity();  ///< See stop_time().
  double stop_plan_time_ = -std::numeric_limits<double>::infinity();
  double latest_stop_time_ = -std::numeric_limits<double>::infinity();
};

}  // namespace canopy::planner
