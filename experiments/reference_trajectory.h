#pragma once

#include <Eigen/Core>

#include "experiments/scenario.h"
#include "vehicles/se3_controller.h"

namespace canopy::experiments {

/// Analytic reference trajectories for missions without a planner (hover, step, circle,
/// figure-eight). Circle and figure-eight start at rest and reach their speed through a smooth
/// time warp (tau'(0) = tau''(0) = 0), so the reference is C^3 from the hover start.
class ReferenceTrajectory {
 public:
  /// `start_W`: the UAV's start position; the shape is laid out relative to it.
  ReferenceTrajectory(const ReferenceSpec& spec, const Eigen::Vector3d& start_W, double start_yaw);

  /// Flat-output setpoint at sim time t >= 0.
  vehicles::FlatOutput Evaluate(double t) const;

  /// Seconds the warp takes to reach full speed.
  double ramp_time() const { return ramp_time_; }

 private:
  ReferenceSpec spec_;
  Eigen::Vector3d start_W_;
  double start_yaw_;
  double omega_ = 0.0;
  double ramp_time_ = 0.0;
};

}  // namespace canopy::experiments
