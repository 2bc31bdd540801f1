#include "experiments/formation_mission.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <cmath>

#include "common/rng_streams.h"
#include "common/wall_clock.h"
#include "experiments/trial_builder.h"
#include "experiments/world_oracle.h"

namespace canopy::experiments {
namespace {

// Sampling of the planned path drawn ahead of a UAV: step and horizon, s.
constexpr double kPlannedPathStep = 0.1;
constexpr double kPlannedPathHorizon = 6.0;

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

// "unsafe clearance=0.31 separation=0.92 speed=1.9 acceleration=2.5": what failed a solve.
std::string PlanStatusDetail(const planner::formation::FormationPlan& plan) {
  std::string detail = planner::formation::ToString(plan.status);
  if (plan.status == planner::formation::PlanStatus::kUnsafe) {
    detail += fmt::format(" clearance={:.3f} separation={:.3f} speed={:.2f} acceleration={:.2f}",
                          plan.min_clearance, plan.min_separation, plan.peak_speed,
                          plan.peak_acceleration);
  }
  return detail;
}

}  // namespace

FormationSchedule MakeFormationSchedule(const Scenario& s) {
  const double hz = s.rates.physics_hz;
  FormationSchedule out;
  // Frames are fitted, inserted and shared at the map share rate (at most the camera rate): a
  // UAV inserts exactly the frames it shares, so every UAV that received them holds the same
  // map. Frames in between would be captured for nothing, so they are not rendered.
  const double map_rate = std::min(s.camera.rate_hz, s.mapping.share_rate_hz);
  out.camera_every = std::max(1, static_cast<int>(std::lround(hz / map_rate)));
  out.tick_every = std::max(1, static_cast<int>(std::lround(hz / s.planning.rate_hz)));
  out.first_tick_step = std::lround(s.planning.first_tick_s * hz);
  out.state_offset = static_cast<int>(std::lround(s.planning.state_wait_s * hz));
  out.adopt_offset = static_cast<int>(std::lround(s.planning.consensus_wait_s * hz));
  if (s.planning.recovery_ticks) {
    out.slots = std::max(1, out.tick_every / (out.adopt_offset + 1));
    out.slot_every = out.tick_every / out.slots;
  } else {
    out.slot_every = out.tick_every;
  }
  return out;
}

FormationMission::FormationMission(const Scenario& scenario,
                                   const world_gen::GeneratedWorld& world,
                                   const std::vector<Eigen::Vector3d>& starts, double start_yaw,
                                   const physics::World* physics, std::vector<SimUav>* uavs,
                                   EventLog* log)
    : scenario_(scenario),
      physics_(physics),
      uavs_(uavs),
      log_(log),
      schedule_(MakeFormationSchedule(scenario)),
      formation_(MakeFormation(scenario.formation)),
      camera_(scenario.camera),
      world_start_z_(world.start_W.z()) {
  const planner::AutopilotParams params = OnboardParams(scenario, world);
  if (params.yaw_policy == planner::YawPolicy::kDpso) {
    frustum_table_ = std::make_unique<planner::active_sensing::FrustumCellTable>(
        params.camera, params.map.grid.resolution);
  }
  std::shared_ptr<const WorldOccupancyOracle> oracle;
  if (scenario.mapping.oracle) oracle = std::make_shared<WorldOccupancyOracle>(world.world);
  for (size_t i = 0; i < starts.size(); ++i) {
    autopilots_.push_back(std::make_unique<planner::Autopilot>(
        static_cast<int>(i), formation_, world.goal_W, starts, start_yaw, params, scenario.seed));
    if (oracle) autopilots_.back()->UseMapOracle(oracle);
    camera_rngs_.push_back(Rng::ForStream(scenario.seed, rng_streams::kCamera + i));
  }
  comms_ = std::make_unique<SwarmComms>(autopilots_, scenario.network, scenario.seed,
                                        params.map.grid);
}

const planner::Autopilot* FormationMission::autopilot(int uav) const {
  return autopilots_.at(static_cast<size_t>(uav)).get();
}

vehicles::FlatOutput FormationMission::Reference(int uav, double t) {
  return ToFlat(autopilots_[static_cast<size_t>(uav)]->Reference(t));
}

std::vector<Eigen::Vector3d> FormationMission::PlannedPath(int uav, double t) const {
  std::vector<Eigen::Vector3d> path;
  if ((*uavs_)[static_cast<size_t>(uav)].crashed) return path;
  const planner::Autopilot& a = *autopilots_[static_cast<size_t>(uav)];
  for (double tau = 0.0; tau <= kPlannedPathHorizon; tau += kPlannedPathStep) {
    path.push_back(a.AgentReference(uav, t + tau).p_W);
  }
  return path;
}

bool FormationMission::Braking(int uav) const {
  return autopilots_.at(static_cast<size_t>(uav))->braking();
}

std::optional<double> FormationMission::MapClearance(int uav, const Eigen::Vector3d& p_W) const {
  const planner::mapping::Esdf& esdf = autopilots_.at(static_cast<size_t>(uav))->map().esdf();
  if (!esdf.InMap(p_W)) return std::nullopt;
  return esdf.Distance(p_W);
}

void FormationMission::BeforeControl(std::int64_t step, double t) {
  comms_->Deliver(t, *uavs_, &occupancy_insert_);
  if (step % schedule_.camera_every == 0) Perception(t);
  PlanningStep(step, t);
}

void FormationMission::Perception(double t) {
  for (SimUav& u : *uavs_) {
    if (u.crashed) continue;
    planner::Autopilot& a = *autopilots_[static_cast<size_t>(u.index)];
    vehicles::DepthFrame& frame = frame_;
    camera_.Capture(*physics_, u.vehicle->state(), u.vehicle->body(), t,
                    &camera_rngs_[static_cast<size_t>(u.index)], &frame);
    planner::FrameResult fitted = a.OnDepthFrame(t, frame.origin_W, frame.points_W, frame.free_W);
    gmm_fit_.Add(fitted.map_ms);
    const std::vector<std::uint8_t> stop = a.CheckFlownPlan(t);
    if (!stop.empty()) {
      log_->Add(t, EventType::kStop, u.index, -1, fmt::format("tick={}", tick_));
      BroadcastConsensus(u.index, t, stop, /*is_stop=*/true);
    }
    if (fitted.message.empty()) continue;
    comms_->Broadcast(u.index, vehicles::Channel::kMap, t, std::move(fitted.message), *uavs_);
  }
}

void FormationMission::PlanningStep(std::int64_t step, double t) {
  const std::int64_t since = step - schedule_.first_tick_step;
  if (since < 0) return;
  const std::int64_t phase = since % schedule_.tick_every;
  // This period's regular tick id; its recovery ticks follow it (ids count slots).
  const auto period_tick =
      static_cast<std::uint32_t>(since / schedule_.tick_every) *
      static_cast<std::uint32_t>(schedule_.slots);
  const std::int64_t slot = phase / schedule_.slot_every;
  if (phase == 0) {
    std::vector<int> all;
    for (const SimUav& u : *uavs_) {
      if (!u.crashed) all.push_back(u.index);
    }
    StartTick(step, t, period_tick, std::move(all));
  } else if (phase % schedule_.slot_every == 0 && slot < schedule_.slots &&
             step > tick_step_ + schedule_.adopt_offset) {
    std::vector<int> wanting;
    for (const SimUav& u : *uavs_) {
      if (!u.crashed && autopilots_[static_cast<size_t>(u.index)]->WantsRecoveryTick(t)) {
        wanting.push_back(u.index);
      }
    }
    if (!wanting.empty()) {
      const std::uint32_t tick = period_tick + static_cast<std::uint32_t>(slot);
      log_->Add(t, EventType::kRecoveryTick, wanting.front(), -1,
                fmt::format("tick={} uavs={}", tick, wanting.size()));
      StartTick(step, t, tick, std::move(wanting));
    }
  }
  const std::int64_t in_tick = step - tick_step_;
  if (in_tick == schedule_.state_offset) {
    for (const int i : participants_) {
      if ((*uavs_)[static_cast<size_t>(i)].crashed) continue;
      planner::Autopilot& a = *autopilots_[static_cast<size_t>(i)];
      const planner::SolveResult solve = a.PlanTick(tick_);
      if (!solve.solved) {
        BroadcastConsensus(i, t, solve.decline, /*is_stop=*/false);
        continue;
      }
      esdf_update_.Add(solve.esdf_ms);
      formation_plan_.Add(solve.plan_ms);
      const auto& plan = a.last_own_plan();
      if (plan && plan->status != planner::formation::PlanStatus::kOk) {
        log_->Add(t, EventType::kPlanStatus, i, -1, PlanStatusDetail(*plan));
      }
      if (scenario_.outputs.plans) LogPlan(t, i);
      BroadcastConsensus(i, t, solve.candidate.empty() ? solve.decline : solve.candidate,
                         /*is_stop=*/false);
    }
  }
  if (in_tick == schedule_.adopt_offset) {
    bool any = false;
    for (const int i : participants_) {
      if ((*uavs_)[static_cast<size_t>(i)].crashed) continue;
      planner::Autopilot& a = *autopilots_[static_cast<size_t>(i)];
      const planner::AdoptResult r = a.Adopt(tick_);
      if (r.adopted) {
        any = true;
        log_->Add(
            t, EventType::kAdopt, i, static_cast<int>(r.sender),
            fmt::format("tick={} cost={:.6g} candidates={}", tick_, r.cost, r.num_candidates));
      } else if (r.braking) {
        const char* why = r.incomplete  ? "incomplete"
                          : r.conflict  ? "conflict"
                          : r.stop.empty() ? "stopped"
                                           : "unsafe";
        log_->Add(t, EventType::kBrake, i, -1,
                  fmt::format("tick={} reason={} heard={}", tick_, why, r.num_heard));
        BroadcastConsensus(i, t, r.stop, /*is_stop=*/true);
      } else if (!a.goal_reached()) {
        log_->Add(t, EventType::kNoCandidate, i, -1, fmt::format("tick={}", tick_));
      }
    }
    if (any) PlanYaws(tick_);
  }
}

void FormationMission::StartTick(std::int64_t step, double t, std::uint32_t tick,
                                 std::vector<int> participants) {
  tick_ = tick;
  tick_step_ = step;
  participants_ = std::move(participants);
  for (const int i : participants_) {
    comms_->Broadcast(i, vehicles::Channel::kState, t,
                      autopilots_[static_cast<size_t>(i)]->BeginTick(tick_, t), *uavs_);
  }
}

void FormationMission::BroadcastConsensus(int uav, double t,
                                          const std::vector<std::uint8_t>& bytes, bool is_stop) {
  if (bytes.empty()) return;
  const planner::Autopilot& a = *autopilots_[static_cast<size_t>(uav)];
  const int copies = is_stop ? a.stop_copies() : a.message_copies();
  for (int c = 0; c < copies; ++c) {
    comms_->Broadcast(uav, vehicles::Channel::kConsensus, t, bytes, *uavs_);
  }
}

void FormationMission::LogPlan(double t, int uav) {
  const planner::Autopilot& a = *autopilots_[static_cast<size_t>(uav)];
  const planner::formation::FormationPlan& p = *a.last_own_plan();
  using nlohmann::json;
  auto points = [](const std::vector<Eigen::Vector3d>& v) {
    json out = json::array();
    for (const Eigen::Vector3d& q : v) out.push_back({q.x(), q.y(), q.z()});
    return out;
  };
  json j = {{"t", t}, {"tick", tick_}, {"uav", uav}, {"status", ToString(p.status)},
            {"cost", std::isfinite(p.cost) ? json(p.cost) : json(nullptr)},
            {"min_clearance", p.min_clearance}, {"min_separation", p.min_separation},
            {"peak_speed", p.peak_speed}, {"peak_acceleration", p.peak_acceleration},
            {"inflation", p.front_end.inflation},
            {"center_path", points(p.front_end.center_path)},
            {"waypoints", points(p.front_end.waypoints)}};
  json agents = json::array();
  for (const std::vector<Eigen::Vector3d>& path : p.front_end.agent_paths) agents.push_back(points(path));
  j["agent_paths"] = agents;
  json splines = json::array();
  for (const planner::formation::UniformBspline& b : p.trajectories) {
    std::vector<Eigen::Vector3d> q;
    for (int k = 0; k < b.num_control_points(); ++k) q.push_back(b.control_points().col(k));
    splines.push_back({{"dt", b.dt()}, {"control_points", points(q)}});
  }
  j["trajectories"] = splines;
  // The map's occupied cells within a metre of the flight height, projected on the ground.
  const planner::mapping::OccupancyGrid& grid = a.map().grid();
  std::set<std::pair<int, int>> columns;
  json cells = json::array();
  const double z = world_start_z_;
  for (const Eigen::Vector3i& c : grid.OccupiedCells()) {
    const Eigen::Vector3d p_W = grid.CellCenter(c);
    if (std::abs(p_W.z() - z) > 1.0 || !columns.insert({c.x(), c.y()}).second) continue;
    cells.push_back({p_W.x(), p_W.y()});
  }
  j["occupied_xy"] = cells;
  j["resolution"] = grid.resolution();
  plans_jsonl_ += j.dump() + "\n";
}

void FormationMission::PlanYaws(std::uint32_t tick) {
  const planner::AutopilotParams& ap = autopilots_.front()->params();
  auto flying = [&](int i) { return !(*uavs_)[static_cast<size_t>(i)].crashed; };
  if (ap.yaw_policy == planner::YawPolicy::kVelocity) {
    bool counted = false;
    for (const int i : participants_) {
      if (!flying(i)) continue;
      planner::Autopilot& a = *autopilots_[static_cast<size_t>(i)];
      const auto req = a.MakeYawRequest();
      if (req) {
        const planner::active_sensing::YawPlan plan =
            planner::active_sensing::VelocityYawPlan(*req, ap.yaw.min_speed);
        // Every UAV plans all yaws from the same swarm plan: the first one's plan counts.
        if (!counted) AddPlannedOverlap(*req, plan);
        counted = true;
        a.SetYawPlan(plan);
      }
    }
    return;
  }
  // DPSO (Alg. 1): every UAV's particle group runs, exchanging group bests over the network's
  // loss model; the exchange is simulated inside the tick (its compute time is not charged in
  // sim time). The problem is posed on the lowest-id flying participant's plan and map: under STGO
  // every UAV holds the same plan, and with map sharing nearly the same map (each inserts its
  // own frames raw and the others' as resampled GMMs); the per-agent-map variant of
  // PlanYawsDpso poses each group on its own map at four times the simulation cost.
  const auto poser = std::find_if(participants_.begin(), participants_.end(), flying);
  if (poser == participants_.end()) return;
  const auto req = autopilots_[static_cast<size_t>(*poser)]->MakeYawRequest();
  if (!req) return;
  Rng rng = Rng::ForStream(scenario_.seed, rng_streams::kDpsoParticles + tick);
  const double t0 = WallMs();
  const planner::active_sensing::SwarmYawRound round = planner::active_sensing::PlanSwarmYawsDpso(
      *req, ap.yaw, *frustum_table_, static_cast<int>(uavs_->size()), tick, rng,
      comms_->DpsoLinks(tick));
  dpso_.Add(WallMs() - t0);
  AddPlannedOverlap(*req, round.plan);
  comms_->AddDpsoTraffic(round.bytes_per_agent);
  for (const int i : participants_) {
    if (flying(i)) autopilots_[static_cast<size_t>(i)]->SetYawPlan(round.plan);
  }
}

void FormationMission::AddPlannedOverlap(const planner::active_sensing::YawPlanRequest& request,
                                         const planner::active_sensing::YawPlan& plan) {
  for (int k = 0; k < request.num_times(); ++k) {
    planned_overlap_sum_ += planner::active_sensing::PlanOverlapRate(request, plan, k);
    ++planned_overlap_count_;
  }
}

MissionFigures FormationMission::Figures(double duration_s) const {
  MissionFigures f;
  if (planned_overlap_count_ > 0) {
    f.fov_overlap_rate_planned_mean = planned_overlap_sum_ / planned_overlap_count_;
  }
  f.gmm_fit = gmm_fit_;
  f.occupancy_insert = occupancy_insert_;
  f.esdf_update = esdf_update_;
  f.formation_plan = formation_plan_;
  f.dpso = dpso_;
  f.bandwidth_map_kbps = comms_->MeanKbps(vehicles::Channel::kMap, duration_s);
  f.bandwidth_consensus_kbps = comms_->MeanKbps(vehicles::Channel::kConsensus, duration_s);
  f.bandwidth_dpso_kbps = comms_->MeanKbps(vehicles::Channel::kDpso, duration_s);
  double total = 0.0;
  for (int c = 0; c < vehicles::kNumChannels; ++c) {
    total += comms_->MeanKbps(static_cast<vehicles::Channel>(c), duration_s);
  }
  f.bandwidth_total_kbps = total;
  return f;
}

}  // namespace canopy::experiments
