#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "experiments/metrics.h"
#include "vehicles/se3_controller.h"

namespace canopy::planner {
class Autopilot;
}
namespace canopy::planner::formation {
struct Formation;
}

namespace canopy::experiments {

/// What the UAVs of a trial fly: the Simulation's loop calls it, and it gives every controller
/// its reference. ReferenceMission flies analytic references; FormationMission runs the paper's
/// onboard system (perception, map sharing, planning ticks, yaw planning).
class Mission {
 public:
  virtual ~Mission() = default;

  /// Work of physics step `step` (at sim time t) before the controllers run: sensing, message
  /// delivery, planning.
  virtual void BeforeControl(std::int64_t step, double t) = 0;
  /// Reference of UAV `uav` at sim time t for its controller.
  virtual vehicles::FlatOutput Reference(int uav, double t) = 0;

  /// Whether the UAVs fly to a goal (success then needs every UAV to arrive).
  virtual bool has_goal() const = 0;
  /// The reference formation (null without one).
  virtual const planner::formation::Formation* formation() const { return nullptr; }
  /// The onboard stack of a UAV (null without one).
  virtual const planner::Autopilot* autopilot(int /*uav*/) const { return nullptr; }
  /// Remaining planned path of a UAV from time t, W (empty without a planner).
  virtual std::vector<Eigen::Vector3d> PlannedPath(int /*uav*/, double /*t*/) const { return {}; }
  /// Whether a UAV's autopilot is braking now (false without one).
  virtual bool Braking(int /*uav*/) const { return false; }
  /// A UAV's own map distance at a point, m (empty without a map, or outside it).
  virtual std::optional<double> MapClearance(int /*uav*/, const Eigen::Vector3d& /*p_W*/) const {
    return std::nullopt;
  }
  /// plans.jsonl text (outputs.plans; empty otherwise).
  virtual const std::string& plans_jsonl() const {
    static const std::string kNone;
    return kNone;
  }
  /// The mission's own figures at the end of a trial of `duration_s` (bandwidth, onboard
  /// timings).
  virtual MissionFigures Figures(double /*duration_s*/) const { return {}; }
};

}  // namespace canopy::experiments
