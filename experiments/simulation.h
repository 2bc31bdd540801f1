#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "experiments/crash_monitor.h"
#include "experiments/event_log.h"
#include "experiments/flight_recorder.h"
#include "experiments/metrics.h"
#include "experiments/mission.h"
#include "experiments/scenario.h"
#include "experiments/sim_uav.h"
#include "physics/world.h"
#include "planner/autopilot.h"
#include "planner/formation/formation.h"
#include "vehicles/quadrotor.h"
#include "vehicles/se3_controller.h"
#include "world_gen/generators.h"

namespace canopy::experiments {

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

/// What drives a UAV's motors at each control tick.
enum class UavControl {
  kAutopilot,        ///< The SE(3) controller on the mission's reference (the default).
  kReference,        ///< The SE(3) controller on the user's reference, not the mission's.
  kRotorSpeeds,      ///< The user's rotor speed commands, rad/s (the motors' lag applies).
  kThrustBodyRates,  ///< The user's collective thrust (N) and body rates (B, rad/s), through
                     ///< vehicles::ComputeRateControl.
};

/// A user's command for one UAV, held from one control tick to the next until replaced. Only the
/// part that its UavControl reads is used.
struct UserCommand {
  Eigen::Vector4d rotor_speed = Eigen::Vector4d::Zero();  ///< rad/s.
  double thrust = 0.0;                                    ///< N.
  Eigen::Vector3d body_rate_B = Eigen::Vector3d::Zero();  ///< rad/s.
  vehicles::FlatOutput reference;                         ///< W.
};

/// One trial: the multi-rate loop over its parts. Deterministic: a pure function of
/// (scenario, seed). Single-threaded.
///
/// Per physics step (rates.physics_hz): the mission's work (FormationMission: messages, depth
/// frames, planning ticks), the SE(3) controllers at rates.control_hz, motors and rotor forces,
/// World::Step, the crash monitor; at rates.record_hz the flight recorder. Metrics are computed
/// from the record at the end (ComputeMetrics).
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
  /// The figures of the trial as far as it ran (what Finish would give now).
  Metrics MetricsSoFar() const;

  /// A user's control of UAV `uav` from the next control tick on (UavControl); the mission and
  /// its onboard stack run on as before, only the motors obey the user. Kinematic vehicles take
  /// kAutopilot and kReference only. Throws std::invalid_argument on a bad index or source.
  void SetControl(int uav, UavControl control);
  UavControl control(int uav) const;
  /// The user's command for UAV `uav` (finite, else std::invalid_argument), held until replaced.
  void Command(int uav, const UserCommand& command);
  /// Physics steps per control tick.
  int control_every() const { return control_every_; }
  const vehicles::QuadrotorModel& model() const { return *model_; }
  const std::string& trajectory_csv() const { return recorder_.csv(); }
  const std::string& events_csv() const { return log_.csv(); }
  const EventLog& events() const { return log_; }
  /// plans.jsonl text (outputs.plans), empty otherwise.
  const std::string& plans_jsonl() const { return mission_->plans_jsonl(); }
  const FlightRecorder& record() const { return recorder_; }
  /// Executed path of each UAV at the record rate (for figures).
  const std::vector<std::vector<Eigen::Vector3d>>& trails() const { return recorder_.trails(); }
  /// The reference formation (formation missions; empty name otherwise).
  const planner::formation::Formation& formation() const;
  /// UAV i's onboard stack (formation missions only; null otherwise).
  const planner::Autopilot* autopilot(int i) const { return mission_->autopilot(i); }
  /// FOV overlap rate of the UAVs' current cameras projected on the ground plane, [0, 1].
  double CurrentFovOverlapRate() const;

 private:
  void ControlStep();
  /// Kinematic vehicles: every flying UAV exactly on its reference at the current time.
  void FollowReferences();
  void Record();
  CollisionContext ContextOf(const Collision& c) const;

  Scenario scenario_;
  double wall_start_ = 0.0;
  world_gen::GeneratedWorld world_;
  std::unique_ptr<physics::World> physics_;
  std::shared_ptr<const vehicles::QuadrotorModel> model_;
  vehicles::Se3ControllerParams controller_;
  CrashMonitor crashes_;
  std::vector<SimUav> uavs_;
  EventLog log_;
  std::unique_ptr<Mission> mission_;
  FlightRecorder recorder_;
  std::vector<CollisionContext> collision_context_;  ///< One per crashes_.collisions().
  struct UserControl {
    UavControl source = UavControl::kAutopilot;
    UserCommand command;
  };
  std::vector<UserControl> controls_;  ///< Per UAV; empty until a user takes control.
  int control_every_ = 1;
  int record_every_ = 1;
  double dt_ = 1e-3;
  bool kinematic_ = false;
  std::int64_t step_ = 0;
  double arrived_since_ = -1.0;
  std::vector<double> arrival_radius_;  ///< Per UAV: within this of the goal it has arrived, m.
  bool finished_ = false;
  Metrics metrics_;
};

/// Builds a trial's simulation (world, physics, vehicles, mission with its onboard stacks), as
/// `canopy run` and `canopy validate` do. A constructor that refuses what the scenario schema
/// let through (std::invalid_argument) is reported as a ScenarioError naming the scenario's file
/// (the schema holds no line for it: line 1, key "<scenario>"), so it exits 2 as bad input.
std::unique_ptr<Simulation> BuildSimulation(const Scenario& scenario);

/// Heading of a body's x axis in the W xy plane, rad.
double HeadingOf(const Eigen::Quaterniond& q_WB);

}  // namespace canopy::experiments
