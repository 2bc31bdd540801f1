#include "experiments/trial_builder.h"

#include <cmath>

#include "experiments/formation_mission.h"
#include "experiments/reference_mission.h"

namespace canopy::experiments {
namespace {

// Start a landed UAV this far above its resting height, so that it does not begin in contact, m.
constexpr double kTakeoffClearance = 1e-3;

}  // namespace

double StartYaw(const world_gen::GeneratedWorld& w) {
  const Eigen::Vector3d heading = w.goal_W - w.start_W;
  return heading.head<2>().norm() > 1e-9 ? std::atan2(heading.y(), heading.x()) : 0.0;
}

std::vector<Eigen::Vector3d> StartPositions(const Scenario& s, const Eigen::Vector3d& start_W,
                                            const Eigen::Vector3d& goal_W) {
  std::vector<Eigen::Vector3d> out;
  if (s.mission.mode == MissionMode::kReference) {
    const int n = s.mission.num_uavs;
    for (int i = 0; i < n; ++i) {
      const double offset = (i - 0.5 * (n - 1)) * s.mission.spacing;
      out.push_back(start_W + Eigen::Vector3d(0.0, offset, 0.0));
    }
    return out;
  }
  const planner::formation::Formation f = MakeFormation(s.formation);
  const Eigen::Vector3d heading = goal_W - start_W;
  const double yaw = heading.head<2>().norm() > 1e-9 ? std::atan2(heading.y(), heading.x()) : 0.0;
  return planner::formation::PlaceFormation(f, start_W, yaw, 1.0);
}

planner::AutopilotParams OnboardParams(const Scenario& scenario,
                                       const world_gen::GeneratedWorld& world) {
  planner::AutopilotParams p = scenario.autopilot;
  p.camera = CameraFrustumOf(scenario.camera);
  p.area_min = world.world.bounds_min;
  p.area_max = world.world.bounds_max;
  return p;
}

std::vector<SimUav> BuildUavs(const Scenario& scenario, const world_gen::GeneratedWorld& world,
                              const std::vector<Eigen::Vector3d>& starts, double start_yaw,
                              std::shared_ptr<const vehicles::QuadrotorModel> model,
                              physics::World* physics) {
  std::vector<SimUav> uavs;
  for (size_t i = 0; i < starts.size(); ++i) {
    SimUav u;
    u.index = static_cast<int>(i);
    physics::BodyState initial;
    initial.p_W = starts[i];
    if (scenario.mission.takeoff) {
      initial.p_W.z() =
          world.world.ground_z + 0.5 * model->params().collision_height + kTakeoffClearance;
    }
    initial.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(start_yaw, Eigen::Vector3d::UnitZ()));
    u.vehicle = std::make_unique<vehicles::Quadrotor>(model, physics, initial);
    u.airborne = !scenario.mission.takeoff;
    uavs.push_back(std::move(u));
  }
  return uavs;
}

std::unique_ptr<Mission> BuildMission(const Scenario& scenario,
                                      const world_gen::GeneratedWorld& world,
                                      const std::vector<Eigen::Vector3d>& starts,
                                      double start_yaw, const physics::World* physics,
                                      std::vector<SimUav>* uavs, EventLog* log) {
  switch (scenario.mission.mode) {
    case MissionMode::kFormation:
      return std::make_unique<FormationMission>(scenario, world, starts, start_yaw, physics, uavs,
                                                log);
    case MissionMode::kReference:
      break;
  }
  return std::make_unique<ReferenceMission>(scenario.mission.reference, starts, start_yaw);
}

}  // namespace canopy::experiments
