#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "experiments/metrics.h"
#include "experiments/scenario.h"
#include "physics/world.h"
#include "planner/active_sensing/perception.h"
#include "planner/autopilot.h"
#include "planner/formation/formation.h"
#include "planner/formation/formation_distortion.h"
#include "vehicles/depth_camera.h"
#include "vehicles/network.h"
#include "vehicles/quadrotor.h"
#include "vehicles/se3_controller.h"
#include "world_gen/generators.h"

namespace canopy::experiments {

class ReferenceTrajectory;

/// Plain snapshot of one UAV for recorders and renderers.
struct UavSnapshot {
  physics::BodyState state;
  Eigen::Vector4d rotor_speed = Eigen::Vector4d::Zero();  ///< rad/s.
  vehicles::FlatOutput reference;
  bool crashed = false;
  bool arrived = false;
  double yaw = 0.0;                      ///< Heading of the body x axis, rad.
  std::vector<Eigen::Vector3d> planned;  ///< Remaining planned path (formation missions), W.
};

/// One trial: the multi-rate loop wiring physics, vehicles, sensing, network and planning.
/// Deterministic: a pure function of (scenario, seed). Single-threaded.
///
/// Per physics step (rates.physics_hz): motors and rotor forces, World::Step, contacts -> crashes.
/// Per control step (rates.control_hz): SE(3) controller on the current reference.
/// Per record step (rates.record_hz): trajectory.csv rows, clearance, tracking error.
class Simulation {
 public:
  explicit Simulation(const Scenario& scenario);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Runs until every UAV arrived or crashed, or the time limit. Calls `on_frame` every
  /// 1 / frame_rate_hz sim seconds when given.
  void Run(const std::function<void(const Simulation&)>& on_frame = {}, double frame_rate_hz = 0.0);
  /// One physics step.
  void Step();
  bool done() const;

  double time() const;
  int num_uavs() const { return static_cast<int>(uavs_.size()); }
  UavSnapshot Snapshot(int uav) const;
  const Scenario& scenario() const { return scenario_; }
  const world_gen::GeneratedWorld& world() const { return world_; }

  /// Final figures; complete after Run (or after Finish when stepping by hand).
  const Metrics& metrics() const { return metrics_; }
  void Finish();
  const std::string& trajectory_csv() const { return trajectory_csv_; }
  const std::string& events_csv() const { return events_csv_; }
  /// Executed path of each UAV at the record rate (for figures).
  const std::vector<std::vector<Eigen::Vector3d>>& trails() const { return trails_; }
  /// The reference formation (formation missions; empty name otherwise).
  const planner::formation::Formation& formation() const { return formation_; }
  /// UAV i's onboard stack (formation missions only; null otherwise).
  const planner::Autopilot* autopilot(int i) const;
  /// FOV overlap rate of the UAVs' current cameras projected on the ground plane, [0, 1].
  double CurrentFovOverlapRate() const;

 private:
  struct Uav;
  void ControlStep();
  void DetectCrashes();
  void Record();
  void LogEvent(const std::string& type, int agent, int other, const std::string& detail);
  void Crash(int uav, const std::string& reason, int other);
  void PerceptionStep();
  void DeliverMessages();
  void PlanningStep();
  void PlanYaws(std::uint32_t tick);
  bool formation_mode() const { return scenario_.mission.mode == MissionMode::kFormation; }
  /// UAV positions for the network's range limit (empty when the range is unlimited).
  std::vector<Eigen::Vector3d> RangePositions() const;

  Scenario scenario_;
  world_gen::GeneratedWorld world_;
  std::unique_ptr<physics::World> physics_;
  std::shared_ptr<const vehicles::QuadrotorModel> model_;
  vehicles::Se3ControllerParams controller_;
  std::vector<std::unique_ptr<Uav>> uavs_;
  std::unique_ptr<vehicles::Network> network_;
  planner::formation::Formation formation_;
  std::unique_ptr<vehicles::DepthCamera> camera_;
  std::unique_ptr<planner::active_sensing::FrustumCellTable> frustum_table_;
  int camera_every_ = 1;
  int tick_every_ = 1;
  std::int64_t first_tick_step_ = 0;
  int state_offset_ = 0;
  int adopt_offset_ = 0;
  std::uint32_t tick_ = 0;
  std::int64_t dpso_messages_ = 0;
  double arrived_since_ = -1.0;
  planner::formation::FormationDistortionStats e_dist_;
  double overlap_sum_ = 0.0;
  std::int64_t overlap_samples_ = 0;
  std::int64_t step_ = 0;
  int control_every_ = 1;
  int record_every_ = 1;
  double dt_ = 1e-3;
  bool finished_ = false;
  Metrics metrics_;
  std::string trajectory_csv_;
  std::string events_csv_;
  std::vector<std::vector<Eigen::Vector3d>> trails_;
  double sq_tracking_error_ = 0.0;
  std::int64_t tracking_samples_ = 0;
  double min_clearance_ = 1e300;
  double wall_start_ = 0.0;
  double last_crash_time_ = 0.0;
};

/// Heading of a body's x axis in the W xy plane, rad.
double HeadingOf(const Eigen::Quaterniond& q_WB);

/// Start positions of the UAVs of a scenario (formation slots around the start, or a line for
/// reference missions), W.
std::vector<Eigen::Vector3d> StartPositions(const Scenario& scenario,
                                            const Eigen::Vector3d& start_W,
                                            const Eigen::Vector3d& goal_W);

}  // namespace canopy::experiments
