#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "experiments/event_log.h"
#include "experiments/mission.h"
#include "experiments/scenario.h"
#include "experiments/sim_uav.h"
#include "physics/world.h"
#include "planner/autopilot.h"
#include "planner/formation/formation.h"
#include "vehicles/quadrotor_model.h"
#include "world_gen/generators.h"

namespace canopy::experiments {

/// Heading from the start towards the goal, rad (0 when they share xy).
double StartYaw(const world_gen::GeneratedWorld& world);

/// Start positions of the UAVs of a scenario (formation slots around the start, or a line for
/// reference missions), W.
std::vector<Eigen::Vector3d> StartPositions(const Scenario& scenario,
                                            const Eigen::Vector3d& start_W,
                                            const Eigen::Vector3d& goal_W);

/// The onboard stack's parameters for a scenario's world: the scenario's, with the camera's
/// frustum and the world's bounds as the operating area.
planner::AutopilotParams OnboardParams(const Scenario& scenario,
                                       const world_gen::GeneratedWorld& world);

/// The UAVs of a trial: a vehicle at each start (hovering, or landed for a take-off), facing
/// `start_yaw`.
std::vector<SimUav> BuildUavs(const Scenario& scenario, const world_gen::GeneratedWorld& world,
                              const std::vector<Eigen::Vector3d>& starts, double start_yaw,
                              std::shared_ptr<const vehicles::QuadrotorModel> model,
                              physics::World* physics);

/// The mission a scenario flies. `uavs`, `physics` and `log` must outlive it.
std::unique_ptr<Mission> BuildMission(const Scenario& scenario,
                                      const world_gen::GeneratedWorld& world,
                                      const std::vector<Eigen::Vector3d>& starts,
                                      double start_yaw, const physics::World* physics,
                                      std::vector<SimUav>* uavs, EventLog* log);

}  // namespace canopy::experiments
