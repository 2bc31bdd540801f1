#pragma once

#include "physics/world.h"
#include "vehicles/se3_controller.h"

namespace canopy::vehicles {

/// The rigid-body state of a quadrotor that flies a flat output exactly (Mellinger and Kumar
/// 2011): position and velocity as given, attitude with body z along the specific thrust
/// a + g e3 and body x at the reference yaw, body rates from jerk and yaw rate. What the
/// kinematic vehicle mode (ego-planner-swarm's "fake drone") flies.
physics::BodyState StateOfFlatOutput(const FlatOutput& reference);

}  // namespace canopy::vehicles
