#include "planner/autopilot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/angles.h"
#include "common/check.h"
#include "common/random.h"
#include "common/rng_streams.h"
#include "common/wall_clock.h"
#include "planner/flight_band_field.h"
#include "planner/swarm_messages.h"

namespace canopy::planner {
namespace {

constexpr double kPriorSampleStep = 0.1;  // s between samples of the prior centre path

}  // namespace

void AutopilotParams::Validate() const {
  map.Validate();
  planner.Validate();
  safety.Validate();
  yaw.Validate();
  camera.Validate();
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("AutopilotParams: ") + name + " = " +
                                  std::to_string(v) + " must be > 0");
    }
  };
  positive("lead_time", lead_time);
  positive("yaw_plan_spacing", yaw_plan_spacing);
  positive("max_yaw_rate", max_yaw_rate);
  positive("goal_reached_distance", goal_reached_distance);
  if (yaw.weights.view_band > 0.0 && !(yaw.weights.view_distance < camera.max_depth)) {
    throw std::invalid_argument(
        "AutopilotParams: yaw.weights.view_distance = " +
        std::to_string(yaw.weights.view_distance) +
        " must be below the camera's max_depth = " + std::to_string(camera.max_depth));
  }
  if (!(yaw_look_ahead >= 0.0 && yaw_look_ahead <= 10.0)) {
    throw std::invalid_argument("AutopilotParams: yaw_look_ahead = " +
                                std::to_string(yaw_look_ahead) + " must be in [0, 10] s");
  }
  if (yaw_plan_points < 1) {
    throw std::invalid_argument("AutopilotParams: yaw_plan_points = " +
                                std::to_string(yaw_plan_points) + " must be >= 1");
  }
  positive("band_below", band_below);
  positive("band_above", band_above);
  if (!(blocked_radius >= 0.0 && blocked_radius <= 5.0)) {
    throw std::invalid_argument("AutopilotParams: blocked_radius must be in [0, 5]");
  }
  if (!(blocked_lifetime > 0.0 && blocked_lifetime <= 1e4)) {
    throw std::invalid_argument("AutopilotParams: blocked_lifetime must be in (0, 1e4]");
  }
  if (planners_per_tick < 0 || planners_per_tick > 65535) {
    throw std::invalid_argument("AutopilotParams: planners_per_tick must be in [0, 65535]");
  }
  if (max_blocked_points < 1 || max_blocked_points > 1000) {
    throw std::invalid_argument("AutopilotParams: max_blocked_points must be in [1, 1000]");
  }
  if (!(recenter_distance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: recenter_distance must be >= 0");
  }
  if (!(swarm_filter_radius >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: swarm_filter_radius must be >= 0");
  }
  if (!(residual_loss > 0.0 && residual_loss < 1.0)) {
    throw std::invalid_argument("AutopilotParams: residual_loss must be in (0, 1)");
  }
  if (max_message_copies < 1) {
    throw std::invalid_argument("AutopilotParams: max_message_copies must be >= 1");
  }
  if (loss_window_ticks < 1) {
    throw std::invalid_argument("AutopilotParams: loss_window_ticks must be >= 1");
  }
  positive("start_tolerance", start_tolerance);
}

Autopilot::Autopilot(int id, const formation::Formation& formation, const Eigen::Vector3d& goal_W,
                     const std::vector<Eigen::Vector3d>& start_positions_W, double start_yaw,
                     const AutopilotParams& params, std::uint64_t seed)
    : id_(id),
      formation_(formation),
      goal_W_(goal_W),
      params_(params),
      seed_(seed),
      map_([&] {
        mapping::MapBuilderParams p = params.map;
        p.sender_id = static_cast<std::uint32_t>(id);
        return p;
      }()),
      map_rng_(Rng::ForStream(seed, rng_streams::kMapFit + static_cast<std::uint64_t>(id))),
      schedule_(start_positions_W, start_yaw),
      safety_(params.safety, params.lead_time, params.planner) {
  formation_.Validate();
  params_.Validate();
  CANOPY_REQUIRE(static_cast<int>(start_positions_W.size()) == formation_.num_agents(),
                 "start_positions_W has " << start_positions_W.size() << " entries for "
                                          << formation_.num_agents() << " agents");
  CANOPY_REQUIRE(id >= 0 && id < formation_.num_agents(), "id = " << id << " out of range");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& s : start_positions_W) centre += s;
  map_centre_W_ = centre / static_cast<double>(start_positions_W.size());
  map_.Recenter(map_centre_W_);
}

std::vector<Eigen::Vector3d> Autopilot::WithoutOtherAgents(
    double t, std::span<const Eigen::Vector3d> points_W) const {
  std::vector<Eigen::Vector3d> others;
  for (int j = 0; j < num_agents(); ++j) {
    if (j != id_) others.push_back(AgentReference(j, t).p_W);
  }
  const double r2 = params_.swarm_filter_radius * params_.swarm_filter_radius;
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(points_W.size());
  for (const Eigen::Vector3d& p : points_W) {
    bool on_agent = false;
    for (const Eigen::Vector3d& o : others) on_agent = on_agent || (p - o).squaredNorm() < r2;
    if (!on_agent) kept.push_back(p);
  }
  return kept;
}

FrameResult Autopilot::OnDepthFrame(double t, const Eigen::Vector3d& origin_W,
                                    std::span<const Eigen::Vector3d> points_W,
                                    std::span<const Eigen::Vector3d> free_ends_W) {
  const double t0 = WallMs();
  FrameResult out;
  out.message =
      map_.OnOwnFrame(t, origin_W, WithoutOtherAgents(t, points_W), &map_rng_, free_ends_W);
  out.map_ms = WallMs() - t0;
  return out;
}

MapMessageResult Autopilot::OnMapMessage(std::span<const std::uint8_t> bytes) {
  const double t0 = WallMs();
  MapMessageResult out;
  out.inserted = map_.OnMessage(bytes);
  out.map_ms = WallMs() - t0;
  return out;
}

MapMessageResult Autopilot::OnMapScan(const mapping::ScanMarks& marks) {
  const double t0 = WallMs();
  MapMessageResult out;
  out.inserted = map_.InsertScan(marks);
  out.map_ms = WallMs() - t0;
  return out;
}

std::vector<std::uint8_t> Autopilot::CheckFlownPlan(double t) {
  if (goal_reached_ || !safety_.FlownPlanBlocked(schedule_, map_.grid(), t)) return {};
  EmergencyStop(t, t);
  return SerializeStopMessage(static_cast<std::uint32_t>(id_), tick_, t);
}

void Autopilot::OnStopMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<StopMessage> m = ParseStopMessage(bytes);
  if (!m || static_cast<int>(m->sender) == id_ || static_cast<int>(m->sender) >= num_agents()) {
    return;
  }
  if (!safety_.braking()) {
    EmergencyStop(m->t, m->t_brake);
    return;
  }
  // Stops merge, whatever order they are heard in: the swarm brakes along the plan flown before
  // the earliest stop time, from the earliest brake start (a UAV that stopped on its own before
  // it heard an earlier stop brakes again as the others do). A later stop changes no brake, but
  // it holds off adoption here as it does at its sender.
  const double t_stop = std::min(safety_.stop_plan_time(), m->t);
  const double t_brake = std::min(safety_.stop_time(), m->t_brake);
  if (t_stop < safety_.stop_plan_time() || t_brake < safety_.stop_time()) {
    EmergencyStop(t_stop, t_brake);
  }
  safety_.OnStop(m->t, m->t_brake);
}

void Autopilot::EmergencyStop(double t, double t_brake) {
  std::optional<SwarmPlan> brake =
      safety_.Brake(schedule_, t, t_brake, tick_, static_cast<std::uint32_t>(id_));
  if (brake) schedule_.Replace(std::move(*brake));
  safety_.OnStop(t, t_brake);
}

TrackingReference Autopilot::AgentReference(int agent, double t) const {
  return schedule_.AgentReference(agent, t);
}

TrackingReference Autopilot::Reference(double t) {
  schedule_.Advance(t);
  TrackingReference r = AgentReference(id_, t);
  schedule_.Yaw(id_, t, params_.max_yaw_rate, &r.yaw, &r.yaw_rate);
  return r;
}

std::vector<std::uint8_t> Autopilot::BeginTick(std::uint32_t tick, double t_tick) {
  tick_ = tick;
  tick_t_start_ = t_tick + params_.lead_time;
  tick_states_.clear();
  heard_.clear();
  std::erase_if(candidates_, [&](const formation::FormationCandidate& c) { return c.tick != tick; });
  // The loss window: this tick and the loss_window_ticks before it.
  states_heard_.try_emplace(tick, 0);
  while (states_heard_.size() > static_cast<size_t>(params_.loss_window_ticks) + 1) {
    states_heard_.erase(states_heard_.begin());
  }
  const formation::AgentStartState own = schedule_.AgentState(id_, tick_t_start_);
  tick_states_[id_] = own;
  return SerializeStateMessage(static_cast<std::uint32_t>(id_), tick, tick_t_start_, own.p_W,
                               own.v_W, own.a_W);
}

void Autopilot::OnStateMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<StateMessage> m = ParseStateMessage(bytes);
  if (!m || static_cast<int>(m->sender) >= num_agents() || static_cast<int>(m->sender) == id_) {
    return;
  }
  // Late ones count for the loss measurement too.
  if (auto it = states_heard_.find(m->tick); it != states_heard_.end()) ++it->second;
  auto& last = last_states_[static_cast<int>(m->sender)];
  if (!last || last->tick <= m->tick) last = *m;
  if (m->tick != tick_) return;
  tick_states_[static_cast<int>(m->sender)] = formation::AgentStartState{m->p_W, m->v_W, m->a_W};
}

SolveResult Autopilot::PlanTick(std::uint32_t tick) {
  CANOPY_CHECK(tick == tick_);
  SolveResult out;
  formation::FormationPlanRequest request;
  request.formation = formation_;
  request.goal_W = goal_W_;
  request.planner_id = static_cast<std::uint32_t>(id_);
  request.t_start = tick_t_start_;
  request.starts = TickStarts();
  request.prior_center_path = schedule_.CenterPath(tick_t_start_, kPriorSampleStep);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const formation::AgentStartState& s : request.starts) centre += s.p_W;
  centre /= static_cast<double>(num_agents());
  if ((centre - goal_W_).norm() < params_.goal_reached_distance) goal_reached_ = true;
  heard_.insert(id_);
  const std::vector<std::uint8_t> decline =
      SerializeDeclineMessage(static_cast<std::uint32_t>(id_), tick, tick_t_start_);
  esdf_current_ = false;
  if (goal_reached_) {
    out.decline = decline;
    return out;
  }
  const double t0 = WallMs();
  // Every UAV's window follows the formation, whether it solves or not: frames outside the
  // window are not kept, and its grid also serves the stop check and the yaw planner.
  if ((centre - map_centre_W_).head<2>().norm() > params_.recenter_distance) {
    // The window moves in xy only; its height stays at the start's.
    map_centre_W_.head<2>() = centre.head<2>();
    map_.Recenter(map_centre_W_);
  }
  const bool drawn = DrawnToSolve(id_, num_agents(), tick, params_.planners_per_tick);
  const bool solves = drawn || safety_.braking() || !adopted_last_tick_;
  request.full_cascade = drawn;
  // A UAV that solves beyond the tick's draw (the swarm brakes, or adopted nothing) looks for a
  // way the whole swarm fits through: a swarm too long for one file that stopped before a gap
  // only one file passes finds every solve through it unsafe, tick after tick, while the drawn
  // planners keep offering the narrowest ways; STGO adopts the cheapest safe candidate of both.
  request.column_clearance = !drawn;
  if (!solves) {
    out.decline = decline;
    return out;
  }
  out.solved = true;
  map_.UpdateEsdf();
  esdf_current_ = true;
  out.esdf_ms = WallMs() - t0;
  const FlightBandField band(&map_.esdf(), map_centre_W_.z() - params_.band_below,
                             map_centre_W_.z() + params_.band_above, params_.area_min,
                             params_.area_max);
  while (!blocked_times_.empty() &&
         tick_t_start_ - blocked_times_.front() > params_.blocked_lifetime) {
    blocked_times_.erase(blocked_times_.begin());
    blocked_points_.erase(blocked_points_.begin());
  }
  const BlockedPointsField blocked(&band, blocked_points_, params_.blocked_radius);
  request.map = blocked_points_.empty() ? static_cast<const DistanceField*>(&band) : &blocked;
  Rng rng = Rng::ForStream(seed_, (static_cast<std::uint64_t>(tick) << 16) ^
                                      (rng_streams::kPlanner + static_cast<std::uint64_t>(id_)));
  const double t1 = WallMs();
  formation::FormationPlan plan = formation::PlanFormation(request, params_.planner, &rng);
  out.plan_ms = WallMs() - t1;
  last_own_plan_ = plan;
  if (plan.status == formation::PlanStatus::kUnsafe && plan.clearance_margin < 0.0) {
    BlockTightestPoint(plan.tightest_point, request.starts);
  }
  // Only safe results become candidates: an unsafe one is no better than keeping the current
  // plan (or braking, when that has become unsafe too).
  if (plan.trajectories.empty() || plan.status != formation::PlanStatus::kOk ||
      !std::isfinite(plan.cost)) {
    out.decline = decline;
    return out;
  }
  formation::FormationCandidate own = formation::MakeFormationCandidate(
      tick, static_cast<std::uint32_t>(id_), plan.cost, plan.trajectories);
  candidates_.push_back(own);
  out.candidate = formation::SerializeFormationCandidate(own);
  return out;
}

void Autopilot::BlockTightestPoint(const Eigen::Vector3d& point,
                                   std::span<const formation::AgentStartState> starts) {
  if (!(params_.blocked_radius > 0.0) || !point.allFinite()) return;
  // A post must not make an agent's start unsafe: the swarm has to be able to leave.
  const double keep_out = params_.blocked_radius + params_.planner.clearance.min_clearance;
  for (const formation::AgentStartState& s : starts) {
    if ((s.p_W - point).head<2>().norm() < keep_out) return;
  }
  if (static_cast<int>(blocked_points_.size()) >= params_.max_blocked_points) {
    blocked_points_.erase(blocked_points_.begin());
    blocked_times_.erase(blocked_times_.begin());
  }
  blocked_points_.push_back(point);
  blocked_times_.push_back(tick_t_start_);
}

void Autopilot::OnCandidateMessage(std::span<const std::uint8_t> bytes) {
  wire::Parsed<formation::FormationCandidate> c = formation::ParseFormationCandidate(bytes);
  if (!c || c->tick != tick_ || c->num_agents != num_agents() ||
      static_cast<int>(c->sender) == id_) {
    return;
  }
  for (const auto& held : candidates_) {
    if (held.sender == c->sender && held.tick == c->tick) return;
  }
  heard_.insert(static_cast<int>(c->sender));
  candidates_.push_back(std::move(*c));
}

void Autopilot::OnDeclineMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<DeclineMessage> m = ParseDeclineMessage(bytes);
  if (!m || m->tick != tick_ || static_cast<int>(m->sender) >= num_agents()) return;
  heard_.insert(static_cast<int>(m->sender));
}

bool DrawnToSolve(int id, int num_agents, std::uint32_t tick, int planners_per_tick) {
  CANOPY_REQUIRE(id >= 0 && id < num_agents, "id " << id << " outside [0, " << num_agents << ")");
  if (planners_per_tick <= 0 || planners_per_tick >= num_agents) return true;
  auto key = [tick](int i) {
    return Rng::ForStream(tick, static_cast<std::uint64_t>(i)).NextU64();
  };
  const std::uint64_t own = key(id);
  int ahead = 0;  // UAVs drawn before this one.
  for (int i = 0; i < num_agents; ++i) {
    const std::uint64_t k = key(i);
    if (k < own || (k == own && i < id)) ++ahead;
  }
  return ahead < planners_per_tick;
}

bool Autopilot::WantsRecoveryTick(double t_tick) const {
  return !goal_reached_ && safety_.braking() && !safety_.MayAdopt(tick_t_start_) &&
         safety_.MayAdopt(t_tick + params_.lead_time);
}

int Autopilot::message_copies() const {
  int expected = 0, received = 0;
  for (const auto& [tick, count] : states_heard_) {
    if (tick >= tick_) continue;  // the current tick's states may still be on their way
    expected += num_agents() - 1;
    received += count;
  }
  // Before the first measurement: as many as allowed (the first plan is adopted then).
  if (expected == 0) return num_agents() > 1 ? params_.max_message_copies : 1;
  if (received >= expected) return 1;
  const double loss = 1.0 - static_cast<double>(received) / expected;
  if (received == 0) return params_.max_message_copies;
  const int copies =
      static_cast<int>(std::ceil(std::log(params_.residual_loss) / std::log(loss) - 1e-9));
  return std::clamp(copies, 1, params_.max_message_copies);
}

std::vector<formation::AgentStartState> Autopilot::TickStarts() const {
  auto at_rest = [](const Eigen::Vector3d& v, const Eigen::Vector3d& a) {
    return v.norm() < 1e-9 && a.norm() < 1e-9;
  };
  std::vector<formation::AgentStartState> starts;
  for (int j = 0; j < num_agents(); ++j) {
    auto it = tick_states_.find(j);
    if (it != tick_states_.end()) {
      starts.push_back(it->second);
      continue;
    }
    formation::AgentStartState s = schedule_.AgentState(j, tick_t_start_);
    // An agent this plan has at rest that last reported itself at rest is where it said: this
    // brings a UAV that missed a stop or an adoption back to the others' states once the
    // swarm is at rest.
    auto last = last_states_.find(j);
    if (last != last_states_.end() && last->second && at_rest(s.v_W, s.a_W) &&
        at_rest(last->second->v_W, last->second->a_W)) {
      s.p_W = last->second->p_W;
    }
    starts.push_back(s);
  }
  return starts;
}

AdoptResult Autopilot::Adopt(std::uint32_t tick) {
  AdoptResult result;
  adopted_last_tick_ = false;
  std::vector<formation::FormationCandidate> pool;
  for (const auto& c : candidates_) {
    if (c.tick != tick) continue;
    if (params_.consensus == ConsensusMode::kOwnResult && static_cast<int>(c.sender) != id_) continue;
    pool.push_back(c);
  }
  result.num_candidates = static_cast<int>(pool.size());
  if (!safety_.MayAdopt(tick_t_start_)) {
    // Keep braking; a later tick plans from the braked states. Every UAV decides on the
    // sender's stop time, so all alike.
    result.braking = true;
    return result;
  }
  if (params_.consensus == ConsensusMode::kStgo) {
    result.num_heard = static_cast<int>(heard_.size());
    result.incomplete = result.num_heard < num_agents();
    const std::vector<formation::AgentStartState> starts = TickStarts();
    for (const formation::FormationCandidate& c : pool) {
      const std::vector<formation::UniformBspline> paths = formation::TrajectoriesOf(c);
      for (int j = 0; j < num_agents(); ++j) {
        const double off = (paths[static_cast<size_t>(j)].Position(0.0) -
                            starts[static_cast<size_t>(j)].p_W).norm();
        result.conflict = result.conflict || !(off <= params_.start_tolerance);
      }
    }
    if ((result.incomplete || result.conflict) && !goal_reached_) {
      // Another UAV may adopt what this one cannot: all brake along the plan flown before the
      // tick. Missing a message, from lead_time after its start, so that the stop reaches
      // everyone first (until then a UAV that adopted flies a candidate, which agrees with that
      // plan to third order); on a conflict the UAVs fly different plans already: at once.
      const double t_brake = tick_t_start_ + (result.conflict ? 0.0 : params_.lead_time);
      EmergencyStop(tick_t_start_, t_brake);
      result.braking = true;
      result.stop =
          SerializeStopMessage(static_cast<std::uint32_t>(id_), tick_, tick_t_start_, t_brake);
      return result;
    }
  }
  const std::optional<size_t> best = formation::SelectLowestCost(pool, tick);
  if (best) {
    const formation::FormationCandidate& c = pool[*best];
    SwarmPlan plan;
    plan.trajectories = formation::TrajectoriesOf(c);
    plan.t_start = tick_t_start_;
    plan.tick = tick;
    plan.sender = c.sender;
    plan.cost = c.cost;
    schedule_.SetPending(std::move(plan));
    safety_.OnAdopt();
    result.adopted = true;
    adopted_last_tick_ = true;
    result.sender = c.sender;
    result.cost = c.cost;
    return result;
  }
  // A UAV that was not drawn to solve updates its ESDF only now that it needs it.
  if (!goal_reached_ && !safety_.braking() && !esdf_current_) map_.UpdateEsdf();
  if (!goal_reached_ && !safety_.braking() &&
      safety_.FlownPlanUnsafe(schedule_, map_.esdf(), tick_t_start_)) {
    // The swarm brakes along the flown plan from this tick's plan start; the stop message makes
    // the UAVs whose maps do not show the danger brake the same way.
    EmergencyStop(tick_t_start_, tick_t_start_);
    result.braking = true;
    result.stop = SerializeStopMessage(static_cast<std::uint32_t>(id_), tick_, tick_t_start_);
  }
  return result;
}

std::optional<active_sensing::YawPlanRequest> Autopilot::MakeYawRequest() const {
  if (!schedule_.PlanAt(tick_t_start_)) return std::nullopt;
  active_sensing::YawPlanRequest req;
  const int n = num_agents();
  const bool look_ahead = params_.yaw_policy == YawPolicy::kDpso && params_.yaw_look_ahead > 0.0;
  for (int k = 0; k < params_.yaw_plan_points; ++k) {
    const double t = tick_t_start_ + k * params_.yaw_plan_spacing;
    req.times.push_back(t);
    std::vector<Eigen::Vector3d> p(static_cast<size_t>(n)), v(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const TrackingReference r = AgentReference(i, t);
      p[static_cast<size_t>(i)] = r.p_W;
      v[static_cast<size_t>(i)] =
          look_ahead ? Eigen::Vector3d((AgentReference(i, t + params_.yaw_look_ahead).p_W - r.p_W) /
                                       params_.yaw_look_ahead)
                     : r.v_W;
    }
    req.p_W.push_back(std::move(p));
    req.v_W.push_back(std::move(v));
  }
  for (int i = 0; i < n; ++i) req.current_yaw.push_back(schedule_.LatestYawAt(i, tick_t_start_));
  req.camera = params_.camera;
  req.map = &map_.grid();
  req.max_yaw_rate = params_.max_yaw_rate;
  req.lead_time = params_.lead_time;
  return req;
}

void Autopilot::SetYawPlan(const active_sensing::YawPlan& plan) {
  CANOPY_REQUIRE(!plan.times.empty(), "empty yaw plan");
  CANOPY_REQUIRE(static_cast<int>(plan.yaw.front().size()) == num_agents(),
                 "yaw plan has " << plan.yaw.front().size() << " agents, expected "
                                 << num_agents());
  std::vector<double> current;
  for (int i = 0; i < num_agents(); ++i) {
    current.push_back(schedule_.LatestYawAt(i, plan.times.front()));
  }
  // The first decision time is the plan start; rate-limit from the yaw flown just before it.
  schedule_.SetPendingYaw(active_sensing::RateLimitYaw(
      plan, current, plan.times.front() - params_.lead_time, params_.max_yaw_rate));
}

}  // namespace canopy::planner
