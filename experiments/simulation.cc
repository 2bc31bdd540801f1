#include "experiments/simulation.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/check.h"
#include "common/angles.h"
#include "experiments/reference_trajectory.h"
#include "planner/active_sensing/fov_geometry.h"
#include "planner/formation/formation_distortion.h"

namespace canopy::experiments {
namespace {

// Sim time after the last crash before a trial whose UAVs have all crashed ends, s.
constexpr double kCrashSettleTime = 2.0;

// Sim time all UAVs must have been at the goal before a formation trial ends, s.
constexpr double kArrivalHoldTime = 1.0;

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double WallMs() { return 1e3 * WallSeconds(); }

vehicles::FlatOutput ToFlat(const planner::TrackingReference& r) {
  vehicles::FlatOutput f;
  f.p_W = r.p_W;
  f.v_W = r.v_W;
  f.a_W = r.a_W;
  f.j_W = r.j_W;
  f.yaw = r.yaw;
  f.yaw_rate = r.yaw_rate;
  return f;
}

planner::formation::Formation MakeFormation(const FormationSpec& spec) {
  planner::formation::Formation f =
      spec.shape == FormationShape::kPoints
          ? planner::formation::FromPoints("points", spec.points)
          : planner::formation::FormationByName(NameOf(spec.shape, kFormationShapeNames));
  for (Eigen::Vector3d& p : f.points_ref) p *= spec.scale;
  f.Validate();
  return f;
}

double StartYaw(const world_gen::GeneratedWorld& w) {
  const Eigen::Vector3d heading = w.goal_W - w.start_W;
  return heading.head<2>().norm() > 1e-9 ? std::atan2(heading.y(), heading.x()) : 0.0;
}

}  // namespace

struct Simulation::Uav {
  int index = 0;
  std::unique_ptr<vehicles::Quadrotor> vehicle;
  std::unique_ptr<ReferenceTrajectory> reference;
  std::unique_ptr<planner::Autopilot> autopilot;
  std::unique_ptr<Rng> camera_rng;
  vehicles::FlatOutput last_reference;
  bool crashed = false;
  bool arrived = false;
  bool airborne = false;
  double arrival_time = 0.0;
  double path_length = 0.0;
  Eigen::Vector3d last_recorded_p_W = Eigen::Vector3d::Zero();
};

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

Simulation::Simulation(const Scenario& scenario) : scenario_(scenario) {
  wall_start_ = WallSeconds();
  world_ = BuildWorld(scenario_);
  physics::WorldConfig world_config;
  dt_ = 1.0 / scenario_.rates.physics_hz;
  world_config.time_step = dt_;
  physics_ = std::make_unique<physics::World>(world_.world, world_config);
  model_ = std::make_shared<const vehicles::QuadrotorModel>(scenario_.vehicle.params);
  controller_ = vehicles::Se3ControllerParams::For(*model_);
  const double hz = scenario_.rates.physics_hz;
  control_every_ = static_cast<int>(std::lround(hz / scenario_.rates.control_hz));
  record_every_ = std::max(1, static_cast<int>(std::lround(hz / scenario_.rates.record_hz)));

  const std::vector<Eigen::Vector3d> starts = StartPositions(scenario_, world_.start_W, world_.goal_W);
  const double start_yaw = StartYaw(world_);
  if (formation_mode()) {
    formation_ = MakeFormation(scenario_.formation);
    camera_ = std::make_unique<vehicles::DepthCamera>(scenario_.camera);
    // Frames are fitted, inserted and shared at the map share rate (at most the camera rate):
    // a UAV inserts exactly the frames it shares, so every UAV that received them holds the
    // same map. Frames in between would be captured for nothing, so they are not rendered.
    const double map_rate = std::min(scenario_.camera.rate_hz, scenario_.mapping.share_rate_hz);
    camera_every_ = std::max(1, static_cast<int>(std::lround(hz / map_rate)));
    tick_every_ = std::max(1, static_cast<int>(std::lround(hz / scenario_.planning.rate_hz)));
    first_tick_step_ = std::lround(scenario_.planning.first_tick_s * hz);
    state_offset_ = static_cast<int>(std::lround(scenario_.planning.state_wait_s * hz));
    adopt_offset_ = static_cast<int>(std::lround(scenario_.planning.consensus_wait_s * hz));
  }
  planner::AutopilotParams autopilot_params = scenario_.autopilot;
  autopilot_params.camera = CameraFrustumOf(scenario_.camera);
  autopilot_params.area_min = world_.world.bounds_min;
  autopilot_params.area_max = world_.world.bounds_max;
  if (formation_mode() && autopilot_params.yaw_policy == planner::YawPolicy::kDpso) {
    frustum_table_ = std::make_unique<planner::active_sensing::FrustumCellTable>(
        autopilot_params.camera, autopilot_params.map.grid.resolution);
  }

  for (size_t i = 0; i < starts.size(); ++i) {
    auto uav = std::make_unique<Uav>();
    uav->index = static_cast<int>(i);
    physics::BodyState initial;
    initial.p_W = starts[i];
    if (scenario_.mission.takeoff) {
      initial.p_W.z() = world_.world.ground_z + 0.5 * model_->params().collision_height + 1e-3;
    }
    initial.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(start_yaw, Eigen::Vector3d::UnitZ()));
    uav->vehicle = std::make_unique<vehicles::Quadrotor>(model_, physics_.get(), initial);
    uav->airborne = !scenario_.mission.takeoff;
    if (formation_mode()) {
      uav->autopilot = std::make_unique<planner::Autopilot>(
          static_cast<int>(i), formation_, world_.goal_W, starts, start_yaw, autopilot_params,
          scenario_.seed);
      uav->camera_rng = std::make_unique<Rng>(Rng::ForStream(scenario_.seed, 0xCA3000 + i));
      uav->last_reference = ToFlat(uav->autopilot->Reference(0.0));
    } else {
      uav->reference =
          std::make_unique<ReferenceTrajectory>(scenario_.mission.reference, starts[i], start_yaw);
      uav->last_reference = uav->reference->Evaluate(0.0);
    }
    uav->last_recorded_p_W = initial.p_W;
    uavs_.push_back(std::move(uav));
  }
  if (formation_mode()) {
    // Every UAV receives the same messages and (nearly always) holds its window at the same
    // place: one walk per message and window serves all receivers (exact; see ScanMemo).
    auto memo = std::make_shared<planner::mapping::ScanMemo>(autopilot_params.map.grid);
    for (auto& u : uavs_) u->autopilot->mutable_map().ShareScans(memo);
  }
  network_ = std::make_unique<vehicles::Network>(num_uavs(), scenario_.network, scenario_.seed);
  trails_.resize(uavs_.size());

  trajectory_csv_ =
      "t,agent,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,rotor0_radps,rotor1_radps,rotor2_radps,"
      "rotor3_radps,ref_px,ref_py,ref_pz,ref_yaw,crashed,e_dist,fov_overlap_rate\n";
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

const planner::Autopilot* Simulation::autopilot(int i) const {
  return uavs_.at(static_cast<size_t>(i))->autopilot.get();
}

UavSnapshot Simulation::Snapshot(int i) const {
  const Uav& u = *uavs_.at(static_cast<size_t>(i));
  UavSnapshot s;
  s.state = u.vehicle->state();
  s.rotor_speed = u.vehicle->rotors().speed;
  s.reference = u.last_reference;
  s.crashed = u.crashed;
  s.arrived = u.arrived;
  s.yaw = HeadingOf(s.state.q_WB);
  if (u.autopilot && !u.crashed) {
    const double t = time();
    for (double tau = 0.0; tau <= 6.0; tau += 0.1) {
      s.planned.push_back(u.autopilot->AgentReference(i, t + tau).p_W);
    }
  }
  return s;
}

double Simulation::CurrentFovOverlapRate() const {
  std::vector<planner::active_sensing::FovTriangle> triangles;
  const double fov = DegToRad(scenario_.camera.fov_deg);
  for (const auto& u : uavs_) {
    if (u->crashed) continue;
    const physics::BodyState s = u->vehicle->state();
    triangles.push_back(planner::active_sensing::MakeFovTriangle(
        s.p_W.head<2>(), HeadingOf(s.q_WB), fov, scenario_.camera.max_range));
  }
  if (triangles.size() < 2) return 0.0;
  return planner::active_sensing::FovOverlapRate(triangles);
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
    u->last_reference = u->autopilot ? ToFlat(u->autopilot->Reference(t)) : u->reference->Evaluate(t);
    const physics::BodyState state = u->vehicle->state();
    const vehicles::ControlOutput out =
        vehicles::ComputeControl(*model_, controller_, state, u->last_reference);
    u->vehicle->SetRotorCommands(out.rotor_speed_cmd);
  }
}

double HeadingOf(const Eigen::Quaterniond& q_WB) {
  const Eigen::Vector3d x_W = q_WB * Eigen::Vector3d::UnitX();
  return std::atan2(x_W.y(), x_W.x());
}

std::vector<Eigen::Vector3d> Simulation::RangePositions() const {
  std::vector<Eigen::Vector3d> positions;
  if (scenario_.network.range_m > 0.0) {
    for (const auto& u : uavs_) positions.push_back(u->vehicle->state().p_W);
  }
  return positions;
}

void Simulation::PerceptionStep() {
  const double t = time();
  const std::vector<Eigen::Vector3d> positions = RangePositions();
  for (auto& u : uavs_) {
    if (u->crashed) continue;
    const vehicles::DepthFrame frame =
        camera_->Capture(*physics_, u->vehicle->state(), u->vehicle->body(), t, u->camera_rng.get());
    std::vector<std::uint8_t> bytes =
        u->autopilot->OnDepthFrame(t, frame.origin_W, frame.points_W);
    metrics_.gmm_fit.Add(u->autopilot->last_map_ms());
    std::vector<std::uint8_t> stop = u->autopilot->CheckFlownPlan(t);
    if (!stop.empty()) {
      LogEvent("stop", u->index, -1, fmt::format("tick={}", tick_));
      network_->Broadcast(u->index, vehicles::Channel::kConsensus, t, std::move(stop), positions);
    }
    if (bytes.empty()) continue;
    network_->Broadcast(u->index, vehicles::Channel::kMap, t, std::move(bytes), positions);
  }
}

void Simulation::DeliverMessages() {
  for (const vehicles::Delivery& d : network_->Deliver(time())) {
    Uav& r = *uavs_[static_cast<size_t>(d.receiver)];
    if (r.crashed || !r.autopilot) continue;
    const std::span<const std::uint8_t> bytes(*d.bytes);
    switch (d.channel) {
      case vehicles::Channel::kMap:
        r.autopilot->OnMapMessage(bytes);
        metrics_.occupancy_insert.Add(r.autopilot->last_map_ms());
        break;
      case vehicles::Channel::kState: r.autopilot->OnStateMessage(bytes); break;
      case vehicles::Channel::kConsensus:
        if (planner::IsStopMessage(bytes)) {
          r.autopilot->OnStopMessage(bytes);
        } else {
          r.autopilot->OnCandidateMessage(bytes);
        }
        break;
      case vehicles::Channel::kDpso: break;  // DPSO exchanges run inside PlanYaws
    }
  }
}

void Simulation::PlanningStep() {
  const std::int64_t since = step_ - first_tick_step_;
  if (since < 0) return;
  const std::int64_t phase = since % tick_every_;
  const double t = time();
  const std::vector<Eigen::Vector3d> positions = RangePositions();
  if (phase == 0) {
    tick_ = static_cast<std::uint32_t>(since / tick_every_);
    for (auto& u : uavs_) {
      if (u->crashed) continue;
      network_->Broadcast(u->index, vehicles::Channel::kState, t,
                          u->autopilot->BeginTick(tick_, t), positions);
    }
  }
  if (phase == state_offset_) {
    for (auto& u : uavs_) {
      if (u->crashed) continue;
      std::vector<std::uint8_t> candidate = u->autopilot->PlanTick(tick_);
      if (u->autopilot->goal_reached()) continue;
      metrics_.esdf_update.Add(u->autopilot->last_esdf_ms());
      metrics_.formation_plan.Add(u->autopilot->last_plan_ms());
      const auto& plan = u->autopilot->last_own_plan();
      if (plan && plan->status != planner::formation::PlanStatus::kOk) {
        LogEvent("plan_status", u->index, -1, planner::formation::ToString(plan->status));
      }
      if (!candidate.empty()) {
        network_->Broadcast(u->index, vehicles::Channel::kConsensus, t, std::move(candidate),
                            positions);
      }
    }
  }
  if (phase == adopt_offset_) {
    bool any = false;
    for (auto& u : uavs_) {
      if (u->crashed) continue;
      const planner::AdoptResult r = u->autopilot->Adopt(tick_);
      if (r.adopted) {
        any = true;
        LogEvent("adopt", u->index, static_cast<int>(r.sender),
                 fmt::format("tick={} cost={:.6g} candidates={}", tick_, r.cost, r.num_candidates));
      } else if (r.braking) {
        LogEvent("brake", u->index, -1, fmt::format("tick={}", tick_));
      } else if (!u->autopilot->goal_reached()) {
        LogEvent("no_candidate", u->index, -1, fmt::format("tick={}", tick_));
      }
    }
    if (any) PlanYaws(tick_);
  }
}

void Simulation::PlanYaws(std::uint32_t tick) {
  const planner::AutopilotParams& ap = uavs_.front()->autopilot->params();
  if (ap.yaw_policy == planner::YawPolicy::kVelocity) {
    for (auto& u : uavs_) {
      if (u->crashed) continue;
      const auto req = u->autopilot->MakeYawRequest();
      if (req) u->autopilot->SetYawPlan(planner::active_sensing::VelocityYawPlan(*req, ap.yaw.min_speed));
    }
    return;
  }
  // DPSO (Alg. 1): every UAV's particle group runs, exchanging group bests over the network's
  // loss model; the exchange is simulated inside the tick (its compute time is not charged in
  // sim time). The problem is posed on the lowest-id flying UAV's plan and map: under STGO
  // every UAV holds the same plan, and with map sharing nearly the same map (each inserts its
  // own frames raw and the others' as resampled GMMs); the per-agent-map variant of
  // PlanYawsDpso poses each group on its own map at four times the simulation cost.
  const Uav* poser = nullptr;
  for (const auto& u : uavs_) {
    if (!u->crashed) {
      poser = u.get();
      break;
    }
  }
  if (!poser) return;
  const auto req = poser->autopilot->MakeYawRequest();
  if (!req) return;
  Rng rng = Rng::ForStream(scenario_.seed, 0xD7500000ULL + tick);
  Rng loss = Rng::ForStream(scenario_.seed, 0xD7510000ULL + tick);
  const double p_loss = scenario_.network.loss_probability;
  const planner::active_sensing::DpsoDeliveryFn delivered = [&](int, int, int) {
    return !loss.Bernoulli(p_loss);
  };
  std::vector<planner::active_sensing::DpsoRoundResult> rounds;
  const double t0 = WallMs();
  const planner::active_sensing::YawPlan plan = planner::active_sensing::PlanYawsDpso(
      *req, ap.yaw, *frustum_table_, num_uavs(), tick, rng, delivered, &rounds);
  metrics_.dpso.Add(WallMs() - t0);
  std::int64_t bytes = 0;
  for (const auto& r : rounds) bytes += r.bytes_sent;
  // bytes_sent counts every receiver addressed; a broadcast is counted once per sender.
  const std::int64_t per_uav = num_uavs() > 1 ? bytes / (num_uavs() - 1) / num_uavs() : 0;
  for (auto& u : uavs_) {
    network_->AddExternalTraffic(u->index, vehicles::Channel::kDpso, per_uav);
    if (!u->crashed) u->autopilot->SetYawPlan(plan);
  }
}

void Simulation::DetectCrashes() {
  const double ground = world_.world.ground_z;
  for (const physics::ContactEvent& c : physics_->contacts()) {
    if (c.body < 0 || c.body >= num_uavs()) continue;
    Uav& u = *uavs_[static_cast<size_t>(c.body)];
    const bool other_flying =
        c.other_body >= 0 && c.other_body < num_uavs() && !uavs_[static_cast<size_t>(c.other_body)]->crashed;
    if (c.other_body >= 0) {
      // A contact between two wrecks (or a wreck resting on another) is no new collision.
      if (u.crashed && !other_flying) continue;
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
    if (!physics::IsFinite(si)) {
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
  double e_dist = std::numeric_limits<double>::quiet_NaN();
  double overlap = std::numeric_limits<double>::quiet_NaN();
  if (formation_mode()) {
    std::vector<Eigen::Vector3d> current;
    for (const auto& u : uavs_) current.push_back(u->vehicle->state().p_W);
    e_dist = planner::formation::FormationDistortion(formation_.points_ref, current);
    e_dist_.Add(e_dist);
    overlap = CurrentFovOverlapRate();
    overlap_sum_ += overlap;
    overlap_samples_ += 1;
  }
  for (auto& u : uavs_) {
    const physics::BodyState s = u->vehicle->state();
    const Eigen::Vector4d& w = u->vehicle->rotors().speed;
    const vehicles::FlatOutput& r = u->last_reference;
    trajectory_csv_ += fmt::format(
        "{:.4f},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},"
        "{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.9g},{:.9g},{:.9g},{:.9g},{},{:.6g},{:.6g}\n",
        t, u->index, s.p_W.x(), s.p_W.y(), s.p_W.z(), s.v_W.x(), s.v_W.y(), s.v_W.z(), s.q_WB.w(),
        s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.w_B.x(), s.w_B.y(), s.w_B.z(), w[0], w[1], w[2], w[3],
        r.p_W.x(), r.p_W.y(), r.p_W.z(), r.yaw, u->crashed ? 1 : 0, e_dist, overlap);
    trails_[static_cast<size_t>(u->index)].push_back(s.p_W);
    if (u->crashed) continue;
    u->path_length += (s.p_W - u->last_recorded_p_W).norm();
    u->last_recorded_p_W = s.p_W;
    sq_tracking_error_ += (s.p_W - r.p_W).squaredNorm();
    tracking_samples_ += 1;
    min_clearance_ = std::min(min_clearance_, world_gen::DistanceToObstacles(world_.world, s.p_W) -
                                                  model_->params().collision_radius);
    if (formation_mode() && !u->arrived &&
        (s.p_W - world_.goal_W).norm() < scenario_.mission.goal_radius) {
      u->arrived = true;
      u->arrival_time = t;
      LogEvent("arrived", u->index, -1, "");
    }
  }
  if (formation_mode() && arrived_since_ < 0.0) {
    bool all = true;
    for (const auto& u : uavs_) all &= u->arrived || u->crashed;
    if (all) arrived_since_ = t;
  }
}

void Simulation::Step() {
  if (formation_mode()) {
    DeliverMessages();
    if (step_ % camera_every_ == 0) PerceptionStep();
    PlanningStep();
  }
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
  if (formation_mode() && arrived_since_ >= 0.0 && time() >= arrived_since_ + kArrivalHoldTime) {
    return true;
  }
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
  if (tracking_samples_ > 0) {
    metrics_.tracking_rms_m = std::sqrt(sq_tracking_error_ / static_cast<double>(tracking_samples_));
  }
  if (min_clearance_ < 1e299) metrics_.min_clearance_m = min_clearance_;
  const bool no_crash = metrics_.crashed_agents.empty() && metrics_.collisions == 0;
  if (formation_mode()) {
    bool all_arrived = true;
    double last_arrival = 0.0;
    for (const auto& u : uavs_) {
      all_arrived &= u->arrived;
      last_arrival = std::max(last_arrival, u->arrival_time);
    }
    metrics_.reached_goal = all_arrived;
    metrics_.success = all_arrived && no_crash;
    metrics_.flight_time_s = all_arrived ? last_arrival : t;
    metrics_.mean_speed_mps = *metrics_.path_length_m / *metrics_.flight_time_s;
    if (e_dist_.count() > 0) {
      metrics_.e_dist_mean = e_dist_.mean();
      metrics_.e_dist_max = e_dist_.max();
    }
    if (overlap_samples_ > 0) metrics_.fov_overlap_rate_mean = overlap_sum_ / overlap_samples_;
    if (!no_crash) {
      metrics_.failure_reason = "crash";
    } else if (!all_arrived) {
      metrics_.failure_reason = "time limit before all UAVs reached the goal";
    }
  } else {
    // Reference missions have no goal: success means no crash over the whole time limit.
    metrics_.flight_time_s = t;
    metrics_.mean_speed_mps = t > 0.0 ? total_path / num_uavs() / t : 0.0;
    metrics_.success = no_crash;
    if (!no_crash) metrics_.failure_reason = "crash";
  }
  auto mean_kbps = [&](vehicles::Channel c) {
    double sum = 0.0;
    for (int i = 0; i < num_uavs(); ++i) sum += t > 0.0 ? network_->BandwidthKbps(i, c, t) : 0.0;
    return sum / num_uavs();
  };
  double total = 0.0;
  for (int c = 0; c < vehicles::kNumChannels; ++c) total += mean_kbps(static_cast<vehicles::Channel>(c));
  metrics_.bandwidth_total_kbps = total;
  if (formation_mode()) {
    metrics_.bandwidth_map_kbps = mean_kbps(vehicles::Channel::kMap);
    metrics_.bandwidth_consensus_kbps = mean_kbps(vehicles::Channel::kConsensus);
    metrics_.bandwidth_dpso_kbps = mean_kbps(vehicles::Channel::kDpso);
  }
}

}  // namespace canopy::experiments
