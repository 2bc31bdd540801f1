#pragma once

#include <memory>

#include "vehicles/quadrotor.h"
#include "vehicles/se3_controller.h"

namespace canopy::experiments {

/// One simulated vehicle and its status in the trial.
struct SimUav {
  int index = 0;
  std::unique_ptr<vehicles::Quadrotor> vehicle;
  vehicles::FlatOutput reference;  ///< What its controller tracked last.
  bool crashed = false;
  bool arrived = false;            ///< Reached the goal region (formation missions).
  bool airborne = false;           ///< Left the ground (a landed start is not a collision).
  double arrival_time = 0.0;       ///< s.
};

}  // namespace canopy::experiments
