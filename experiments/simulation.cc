#include "experiments/simulation.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/angles.h"
#include "common/check.h"
#include "common/wall_clock.h"
#include "experiments/config_io.h"
#include "experiments/trial_builder.h"
#include "planner/active_sensing/fov_geometry.h"
#include "planner/formation/astar_front_end.h"
#include "planner/formation/formation_distortion.h"
#include "vehicles/flatness.h"

namespace canopy::experiments {
namespace {

// Sim time after the last crash before a trial whose UAVs have all crashed ends, s.
constexpr double kCrashSettleTime = 2.0;

// Sim time all UAVs must have been at the goal before a formation trial ends, s.
constexpr double kArrivalHoldTime = 1.0;

physics::WorldConfig PhysicsConfig(const Scenario& s) {
  physics::WorldConfig c;
  c.time_step = 1.0 / s.rates.physics_hz;
  return c;
}

}  // namespace

Simulation::Simulation(const Scenario& scenario)
    : scenario_(scenario),
      wall_start_(1e-3 * WallMs()),
      world_(BuildWorld(scenario_)),
      physics_(std::make_unique<physics::World>(world_.world, PhysicsConfig(scenario_))),
      model_(std::make_shared<const vehicles::QuadrotorModel>(scenario_.vehicle.params)),
      controller_(vehicles::Se3ControllerParams::For(*model_)),
      crashes_(model_->params().collision_radius, world_.world.ground_z) {
  dt_ = 1.0 / scenario_.rates.physics_hz;
  kinematic_ = scenario_.vehicle.dynamics == VehicleDynamics::kKinematic;
  const double hz = scenario_.rates.physics_hz;
  control_every_ = static_cast<int>(std::lround(hz / scenario_.rates.control_hz));
  record_every_ = std::max(1, static_cast<int>(std::lround(hz / scenario_.rates.record_hz)));

  const std::vector<Eigen::Vector3d> starts =
      StartPositions(scenario_, world_.start_W, world_.goal_W);
  const double start_yaw = StartYaw(world_);
  uavs_ = BuildUavs(scenario_, world_, starts, start_yaw, model_, physics_.get());
  mission_ = BuildMission(scenario_, world_, starts, start_yaw, physics_.get(), &uavs_, &log_);
  for (SimUav& u : uavs_) u.reference = mission_->Reference(u.index, 0.0);
  arrival_radius_.assign(uavs_.size(), scenario_.mission.goal_radius);
  if (const planner::formation::Formation* f = mission_->formation()) {
    // The formation's centre stops planning within goal_reached_distance of the goal, so a UAV
    // ends up to its slot's reach from the centre farther out: its slot's distance (the ends of
    // a line of 8 are 4.2 m from it), or its place in the column of files that trees near the
    // goal squeeze a large swarm into (16 UAVs in two files of 8: up to 3.2 m). It has arrived
    // within that much, if that is more than goal_radius.
    const std::vector<double> reaches =
        planner::formation::SlotReaches(*f, scenario_.autopilot.planner.front_end);
    for (size_t i = 0; i < arrival_radius_.size() && i < reaches.size(); ++i) {
      arrival_radius_[i] =
          std::max(arrival_radius_[i], reaches[i] + scenario_.autopilot.goal_reached_distance);
    }
  }
  metrics_.scenario = scenario_.name;
  metrics_.seed = scenario_.seed;
  // Spin the rotors up to hover for a hovering start, so t = 0 is in equilibrium.
  if (!scenario_.mission.takeoff) {
    for (SimUav& u : uavs_) {
      u.vehicle->SetRotorSpeeds(Eigen::Vector4d::Constant(model_->HoverSpeed()));
    }
  }
  ControlStep();
  Record();
}

Simulation::~Simulation() = default;

double Simulation::time() const { return physics_->time(); }

const planner::formation::Formation& Simulation::formation() const {
  static const planner::formation::Formation kNone{};
  const planner::formation::Formation* f = mission_->formation();
  return f ? *f : kNone;
}

UavSnapshot Simulation::Snapshot(int i) const {
  const SimUav& u = uavs_.at(static_cast<size_t>(i));
  UavSnapshot s;
  s.state = u.vehicle->state();
  s.rotor_speed = u.vehicle->rotors().speed;
  s.reference = u.reference;
  s.crashed = u.crashed;
  s.arrived = u.arrived;
  s.yaw = HeadingOf(s.state.q_WB);
  s.planned = mission_->PlannedPath(i, time());
  return s;
}

double Simulation::CurrentFovOverlapRate() const {
  std::vector<planner::active_sensing::FovTriangle> triangles;
  const double fov = DegToRad(scenario_.camera.fov_deg);
  for (const SimUav& u : uavs_) {
    if (u.crashed) continue;
    const physics::BodyState s = u.vehicle->state();
    triangles.push_back(planner::active_sensing::MakeFovTriangle(
        s.p_W.head<2>(), HeadingOf(s.q_WB), fov, scenario_.camera.max_range));
  }
  if (triangles.size() < 2) return 0.0;
  return planner::active_sensing::FovOverlapRate(triangles);
}

void Simulation::ControlStep() {
  const double t = time();
  for (SimUav& u : uavs_) {
    if (u.crashed) continue;
    // The mission's reference is asked for whatever drives the UAV, so that the mission runs
    // the same with and without a user's control.
    u.reference = mission_->Reference(u.index, t);
    const UserControl* user =
        controls_.empty() ? nullptr : &controls_[static_cast<size_t>(u.index)];
    if (user != nullptr && user->source == UavControl::kReference) {
      u.reference = user->command.reference;
    }
    if (kinematic_) continue;
    Eigen::Vector4d rotor_cmd;
    if (user != nullptr && user->source == UavControl::kRotorSpeeds) {
      rotor_cmd = user->command.rotor_speed;
    } else if (user != nullptr && user->source == UavControl::kThrustBodyRates) {
      rotor_cmd = vehicles::ComputeRateControl(*model_, controller_, u.vehicle->state(),
                                               user->command.thrust, user->command.body_rate_B)
                      .rotor_speed_cmd;
    } else {
      rotor_cmd = vehicles::ComputeControl(*model_, controller_, u.vehicle->state(), u.reference)
                      .rotor_speed_cmd;
    }
    u.vehicle->SetRotorCommands(rotor_cmd);
  }
}

double HeadingOf(const Eigen::Quaterniond& q_WB) {
  const Eigen::Vector3d x_W = q_WB * Eigen::Vector3d::UnitX();
  return std::atan2(x_W.y(), x_W.x());
}

void Simulation::Record() {
  RecordStep step;
  step.t = time();
  step.e_dist = std::numeric_limits<double>::quiet_NaN();
  step.fov_overlap = std::numeric_limits<double>::quiet_NaN();
  if (const planner::formation::Formation* f = mission_->formation()) {
    std::vector<Eigen::Vector3d> current;
    for (const SimUav& u : uavs_) current.push_back(u.vehicle->state().p_W);
    step.e_dist = planner::formation::FormationDistortion(f->points_ref, current);
    step.fov_overlap = CurrentFovOverlapRate();
  }
  for (SimUav& u : uavs_) {
    step.uavs.push_back(
        UavSample{u.index, u.vehicle->state(), u.vehicle->rotors().speed, u.reference, u.crashed});
    if (u.crashed || !mission_->has_goal() || u.arrived) continue;
    if ((u.vehicle->state().p_W - world_.goal_W).norm() <
        arrival_radius_[static_cast<size_t>(u.index)]) {
      u.arrived = true;
      u.arrival_time = step.t;
      log_.Add(step.t, EventType::kArrived, u.index, -1, "");
    }
  }
  if (mission_->has_goal() && arrived_since_ < 0.0) {
    bool all = true;
    for (const SimUav& u : uavs_) all &= u.arrived || u.crashed;
    if (all) arrived_since_ = step.t;
  }
  recorder_.Add(std::move(step));
}

void Simulation::Step() {
  mission_->BeforeControl(step_, time());
  if (step_ % control_every_ == 0) ControlStep();
  for (SimUav& u : uavs_) {
    if (kinematic_ && !u.crashed) continue;
    u.vehicle->StepMotors(dt_);
    u.vehicle->ApplyForces();
  }
  physics_->Step();
  ++step_;
  if (kinematic_) FollowReferences();
  const size_t known = crashes_.collisions().size();
  crashes_.Update(time(), physics_->contacts(), &uavs_, &log_);
  for (size_t k = known; k < crashes_.collisions().size(); ++k) {
    collision_context_.push_back(ContextOf(crashes_.collisions()[k]));
  }
  if (step_ % record_every_ == 0) Record();
}

CollisionContext Simulation::ContextOf(const Collision& c) const {
  const SimUav& u = uavs_[static_cast<size_t>(c.uav)];
  const double radius = model_->params().collision_radius;
  CollisionContext x;
  x.braking = mission_->Braking(c.uav);
  if (const std::optional<double> d = mission_->MapClearance(c.uav, u.reference.p_W)) {
    x.planned_clearance_m = *d - radius;
  }
  x.reference_clearance_m = world_gen::DistanceToObstacles(world_.world, u.reference.p_W) - radius;
  const Eigen::Vector3d p_W = u.vehicle->state().p_W;
  x.true_clearance_m = c.other_uav >= 0
                           ? (uavs_[static_cast<size_t>(c.other_uav)].vehicle->state().p_W - p_W)
                                     .norm() - 2.0 * radius
                           : world_gen::DistanceToObstacles(world_.world, p_W) - radius;
  x.tracking_error_m = (p_W - u.reference.p_W).norm();
  return x;
}

void Simulation::FollowReferences() {
  const double t = time();
  for (SimUav& u : uavs_) {
    if (u.crashed) continue;
    u.reference = mission_->Reference(u.index, t);
    if (control(u.index) == UavControl::kReference) {
      u.reference = controls_[static_cast<size_t>(u.index)].command.reference;
    }
    u.vehicle->Teleport(vehicles::StateOfFlatOutput(u.reference));
  }
}

bool Simulation::done() const {
  if (time() >= scenario_.mission.time_limit_s - 0.5 * dt_) return true;
  if (mission_->has_goal() && arrived_since_ >= 0.0 && time() >= arrived_since_ + kArrivalHoldTime) {
    return true;
  }
  // Once every UAV has crashed, keep simulating a little so the fall is logged (and filmed).
  bool all_crashed = true;
  for (const SimUav& u : uavs_) all_crashed &= u.crashed;
  return all_crashed && time() >= crashes_.last_crash_time() + kCrashSettleTime;
}

void Simulation::Run(const std::function<void(const Simulation&)>& on_frame, double frame_rate_hz) {
  double next_frame = 0.0;
  const double frame_dt = frame_rate_hz > 0.0 ? 1.0 / frame_rate_hz : 0.0;
  while (!done()) {
    if (on_frame && frame_dt > 0.0 && time() + 0.5 * dt_ >= next_frame) {
      on_frame(*this);
      next_frame += frame_dt;
    }
    Step();
  }
  Finish();
}

void Simulation::Finish() {
  if (finished_) return;
  finished_ = true;
  metrics_ = MetricsSoFar();
}

Metrics Simulation::MetricsSoFar() const {
  TrialRecord r;
  r.scenario = scenario_.name;
  r.seed = scenario_.seed;
  r.has_goal = mission_->has_goal();
  r.steps = &recorder_.steps();
  for (const SimUav& u : uavs_) {
    r.arrival_time_s.push_back(u.arrived ? std::optional<double>(u.arrival_time) : std::nullopt);
  }
  r.collisions = static_cast<int>(crashes_.collisions().size());
  r.collision_list = &crashes_.collisions();
  r.collision_context = &collision_context_;
  r.events = &log_.events();
  r.goal_W = world_.goal_W;
  r.crashed_agents = crashes_.crashed_agents();
  r.sim_time_s = time();
  r.wall_time_s = 1e-3 * WallMs() - wall_start_;
  r.world = &world_.world;
  r.collision_radius = model_->params().collision_radius;
  r.mission = mission_->Figures(r.sim_time_s);
  return ComputeMetrics(r);
}

void Simulation::SetControl(int uav, UavControl control) {
  CANOPY_REQUIRE(uav >= 0 && uav < num_uavs(), "uav = " << uav);
  CANOPY_REQUIRE(
      !kinematic_ || control == UavControl::kAutopilot || control == UavControl::kReference,
      "kinematic vehicles follow references only");
  controls_.resize(uavs_.size());
  controls_[static_cast<size_t>(uav)].source = control;
}

void Simulation::Command(int uav, const UserCommand& command) {
  CANOPY_REQUIRE(uav >= 0 && uav < num_uavs(), "uav = " << uav);
  CANOPY_REQUIRE(command.rotor_speed.allFinite() && std::isfinite(command.thrust) &&
                     command.body_rate_B.allFinite() && command.reference.p_W.allFinite() &&
                     command.reference.v_W.allFinite() && command.reference.a_W.allFinite() &&
                     command.reference.j_W.allFinite() && std::isfinite(command.reference.yaw) &&
                     std::isfinite(command.reference.yaw_rate),
                 "the command is not finite");
  controls_.resize(uavs_.size());
  controls_[static_cast<size_t>(uav)].command = command;
}

UavControl Simulation::control(int uav) const {
  CANOPY_REQUIRE(uav >= 0 && uav < num_uavs(), "uav = " << uav);
  return controls_.empty() ? UavControl::kAutopilot : controls_[static_cast<size_t>(uav)].source;
}

std::unique_ptr<Simulation> BuildSimulation(const Scenario& scenario) {
  try {
    return std::make_unique<Simulation>(scenario);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(scenario.source_file, 1, "<scenario>",
                        std::string("validates but cannot be flown: ") + e.what());
  }
}

}  // namespace canopy::experiments
