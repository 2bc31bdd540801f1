#include "experiments/simulation.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/check.h"
#include "experiments/reference_trajectory.h"

namespace canopy::experiments {
namespace {

// Sim time after the last crash before a trial whose UAVs have all crashed ends, s.
constexpr double kCrashSettleTime = 2.0;

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

struct Simulation::Uav {
  int index = 0;
  std::unique_ptr<vehicles::Quadrotor> vehicle;
  std::unique_ptr<ReferenceTrajectory> reference;
  vehicles::FlatOutput last_reference;
  bool crashed = false;
  bool arrived = false;
  bool airborne = false;
  double arrival_time = 0.0;
  double path_length = 0.0;
  Eigen::Vector3d last_recorded_p_W = Eigen::Vector3d::Zero();
};

std::vector<Eigen::Vector3d> StartPositions(const Scenario& s, const Eigen::Vector3d& start_W) {
  std::vector<Eigen::Vector3d> out;
  if (s.mission.mode == "reference") {
    const int n = s.mission.num_uavs;
    for (int i = 0; i < n; ++i) {
      const double offset = (i - 0.5 * (n - 1)) * s.mission.spacing;
      out.push_back(start_W + Eigen::Vector3d(0.0, offset, 0.0));
    }
    return out;
  }
  throw std::invalid_argument("mission.mode 'formation' is not available in this build yet");
}

Simulation::Simulation(const Scenario& scenario) : scenario_(scenario) {
  wall_start_ = WallSeconds();
  world_ = BuildWorld(scenario_);
  physics::WorldConfig world_config;
  dt_ = 1.0 / scenario_.rates.physics_hz;
  world_config.time_step = dt_;
  physics_ = std::make_unique<physics::World>(world_.world, world_config);
  model_ = std::make_shared<const vehicles::QuadrotorModel>(scenario_.vehicle.params);
  controller_ = vehicles::Se3ControllerParams::For(*model_);
  control_every_ = static_cast<int>(std::lround(scenario_.rates.physics_hz / scenario_.rates.control_hz));
  record_every_ = std::max(1, static_cast<int>(std::lround(scenario_.rates.physics_hz / scenario_.rates.record_hz)));

  const std::vector<Eigen::Vector3d> starts = StartPositions(scenario_, world_.start_W);
  const Eigen::Vector3d heading = world_.goal_W - world_.start_W;
  const double start_yaw = heading.head<2>().norm() > 1e-9 ? std::atan2(heading.y(), heading.x()) : 0.0;
  for (size_t i = 0; i < starts.size(); ++i) {
    auto uav = std::make_unique<Uav>();
    uav->index = static_cast<int>(i);
    physics::BodyState initial;
    initial.p_W = starts[i];
    if (scenario_.mission.takeoff) {
      initial.p_W.z() = world_.world.ground_z + 0.5 * model_->params().collision_height + 1e-3;
    }
    initial.v_W.setZero();
    initial.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(start_yaw, Eigen::Vector3d::UnitZ()));
    initial.w_B.setZero();
    uav->vehicle = std::make_unique<vehicles::Quadrotor>(model_, physics_.get(), initial);
    uav->airborne = !scenario_.mission.takeoff;
    uav->reference =
        std::make_unique<ReferenceTrajectory>(scenario_.mission.reference, starts[i], start_yaw);
    uav->last_reference = uav->reference->Evaluate(0.0);
    uav->last_recorded_p_W = initial.p_W;
    uavs_.push_back(std::move(uav));
  }
  network_ = std::make_unique<vehicles::Network>(num_uavs(), scenario_.network, scenario_.seed);
  trails_.resize(uavs_.size());

  trajectory_csv_ =
      "t,agent,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,rotor0_radps,rotor1_radps,rotor2_radps,"
      "rotor3_radps,ref_px,ref_py,ref_pz,ref_yaw,crashed\n";
  events_csv_ = "t,type,agent,other,detail\n";
  metrics_.scenario = scenario_.name;
  metrics_.seed = scenario_.seed;
  // Spin the rotors up to hover for a hovering start, so t = 0 is in equilibrium.
  if (!scenario_.mission.takeoff) {
    for (auto& u : uavs_) u->vehicle->SetRotorSpeeds(Eigen::Vector4d::Constant(model_->HoverSpeed()));
  }
  ControlStep();
  Record();
}

Simulation::~Simulation() = default;

double Simulation::time() const { return physics_->time(); }

UavSnapshot Simulation::Snapshot(int i) const {
  const Uav& u = *uavs_.at(static_cast<size_t>(i));
  UavSnapshot s;
  s.state = u.vehicle->state();
  s.rotor_speed = u.vehicle->rotors().speed;
  s.reference = u.last_reference;
  s.crashed = u.crashed;
  s.arrived = u.arrived;
  return s;
}

void Simulation::LogEvent(const std::string& type, int agent, int other, const std::string& detail) {
  events_csv_ += fmt::format("{:.4f},{},{},{},{}\n", time(), type, agent, other, detail);
}

void Simulation::Crash(int i, const std::string& reason, int other) {
  Uav& u = *uavs_[static_cast<size_t>(i)];
  if (u.crashed) return;
  u.crashed = true;
  u.vehicle->MarkCrashed();
  metrics_.crashed_agents.push_back(i);
  last_crash_time_ = time();
  LogEvent("crash", i, other, reason);
}

void Simulation::ControlStep() {
  const double t = time();
  for (auto& u : uavs_) {
    if (u->crashed) continue;
    u->last_reference = u->reference->Evaluate(t);
    const physics::BodyState state = u->vehicle->state();
    const vehicles::ControlOutput out =
        vehicles::ComputeControl(*model_, controller_, state, u->last_reference);
    u->vehicle->SetRotorCommands(out.rotor_speed_cmd);
  }
}

void Simulation::DetectCrashes() {
  const double ground = world_.world.ground_z;
  for (const physics::ContactEvent& c : physics_->contacts()) {
    if (c.body < 0 || c.body >= num_uavs()) continue;
    Uav& u = *uavs_[static_cast<size_t>(c.body)];
    if (c.other_body >= 0) {
      metrics_.collisions += 1;
      LogEvent("collision", c.body, c.other_body, fmt::format("uav impulse={:.4g}", c.impulse));
      Crash(c.body, "uav contact", c.other_body);
      if (c.other_body < num_uavs()) Crash(c.other_body, "uav contact", c.body);
    } else if (c.obstacle_id == world_gen::kGroundId) {
      if (u.airborne && !u.crashed) {
        metrics_.collisions += 1;
        LogEvent("collision", c.body, -1, fmt::format("ground impulse={:.4g}", c.impulse));
        Crash(c.body, "ground contact", -1);
      }
    } else if (!u.crashed) {
      metrics_.collisions += 1;
      LogEvent("collision", c.body, -1,
               fmt::format("obstacle={} impulse={:.4g}", c.obstacle_id, c.impulse));
      Crash(c.body, fmt::format("obstacle {} contact", c.obstacle_id), -1);
    }
  }
  // Centre distance below the collision distance counts as a collision too (PAPER.md sec. 4),
  // and a non-finite state ends the flight.
  const double min_sep = 2.0 * model_->params().collision_radius;
  for (int i = 0; i < num_uavs(); ++i) {
    Uav& a = *uavs_[static_cast<size_t>(i)];
    const physics::BodyState si = a.vehicle->state();
    if (!si.p_W.allFinite() || !si.v_W.allFinite() || !si.w_B.allFinite()) {
      Crash(i, "non-finite state", -1);
      continue;
    }
    if (!a.airborne && si.p_W.z() > ground + 0.3) a.airborne = true;
    if (a.crashed) continue;
    for (int j = i + 1; j < num_uavs(); ++j) {
      Uav& b = *uavs_[static_cast<size_t>(j)];
      if (b.crashed) continue;
      if ((b.vehicle->state().p_W - si.p_W).norm() < min_sep) {
        metrics_.collisions += 1;
        LogEvent("collision", i, j, "centre distance below collision distance");
        Crash(i, "uav proximity", j);
        Crash(j, "uav proximity", i);
      }
    }
  }
}

void Simulation::Record() {
  const double t = time();
  for (auto& u : uavs_) {
    const physics::BodyState s = u->vehicle->state();
    const Eigen::Vector4d& w = u->vehicle->rotors().speed;
    const vehicles::FlatOutput& r = u->last_reference;
    trajectory_csv_ += fmt::format(
        "{:.4f},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},"
        "{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.9g},{:.9g},{:.9g},{:.9g},{}\n",
        t, u->index, s.p_W.x(), s.p_W.y(), s.p_W.z(), s.v_W.x(), s.v_W.y(), s.v_W.z(), s.q_WB.w(),
        s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.w_B.x(), s.w_B.y(), s.w_B.z(), w[0], w[1], w[2], w[3],
        r.p_W.x(), r.p_W.y(), r.p_W.z(), r.yaw, u->crashed ? 1 : 0);
    trails_[static_cast<size_t>(u->index)].push_back(s.p_W);
    if (u->crashed) continue;
    u->path_length += (s.p_W - u->last_recorded_p_W).norm();
    u->last_recorded_p_W = s.p_W;
    sq_tracking_error_ += (s.p_W - r.p_W).squaredNorm();
    tracking_samples_ += 1;
    min_clearance_ = std::min(min_clearance_, world_gen::DistanceToObstacles(world_.world, s.p_W) -
                                                  model_->params().collision_radius);
  }
}

void Simulation::Step() {
  if (step_ % control_every_ == 0) ControlStep();
  for (auto& u : uavs_) {
    u->vehicle->StepMotors(dt_);
    u->vehicle->ApplyForces();
  }
  physics_->Step();
  ++step_;
  DetectCrashes();
  if (step_ % record_every_ == 0) Record();
}

bool Simulation::done() const {
  if (time() >= scenario_.mission.time_limit_s - 0.5 * dt_) return true;
  // Once every UAV has crashed, keep simulating a little so the fall is logged (and filmed).
  bool all_crashed = true;
  for (const auto& u : uavs_) all_crashed &= u->crashed;
  return all_crashed && time() >= last_crash_time_ + kCrashSettleTime;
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
  const double t = time();
  metrics_.sim_time_s = t;
  metrics_.wall_time_s = WallSeconds() - wall_start_;
  double total_path = 0.0;
  for (const auto& u : uavs_) total_path += u->path_length;
  metrics_.path_length_m = total_path / num_uavs();
  metrics_.flight_time_s = t;
  metrics_.mean_speed_mps = t > 0.0 ? total_path / num_uavs() / t : 0.0;
  if (tracking_samples_ > 0) {
    metrics_.tracking_rms_m = std::sqrt(sq_tracking_error_ / static_cast<double>(tracking_samples_));
  }
  if (min_clearance_ < 1e299) metrics_.min_clearance_m = min_clearance_;
  // Reference missions have no goal: success means no crash over the whole time limit.
  metrics_.reached_goal = false;
  metrics_.success = metrics_.crashed_agents.empty() && metrics_.collisions == 0;
  if (!metrics_.success) metrics_.failure_reason = "crash";
  double total_kbps = 0.0;
  for (int c = 0; c < vehicles::kNumChannels; ++c) {
    double sum = 0.0;
    for (int i = 0; i < num_uavs(); ++i) {
      sum += t > 0.0 ? network_->BandwidthKbps(i, static_cast<vehicles::Channel>(c), t) : 0.0;
    }
    total_kbps += sum / num_uavs();
  }
  metrics_.bandwidth_total_kbps = total_kbps;
}

}  // namespace canopy::experiments
