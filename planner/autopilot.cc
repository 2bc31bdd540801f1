#include "planner/autopilot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/angles.h"
#include "common/check.h"
#include "planner/flight_band_field.h"
#include "planner/swarm_messages.h"

namespace canopy::planner {
namespace {

double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

constexpr double kPriorSampleStep = 0.1;  // s between samples of the prior centre path
constexpr double kStopSampleStep = 0.05;  // s between samples of the emergency check
// m the swarm may lose below its closest agent's clearance when that is inside stop_clearance:
// the planner's start slack (6 cm, on the ESDF) plus the difference between the ESDF and the
// distance to the nearest occupied cell centre, so that a plan the planner accepted next to a
// trunk is not stopped at once.
constexpr double kStopSlack = 0.1;

}  // namespace

void AutopilotParams::Validate() const {
  map.Validate();
  planner.Validate();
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
  if (yaw_plan_points < 1) {
    throw std::invalid_argument("AutopilotParams: yaw_plan_points = " +
                                std::to_string(yaw_plan_points) + " must be >= 1");
  }
  positive("band_below", band_below);
  positive("band_above", band_above);
  if (!(recenter_distance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: recenter_distance must be >= 0");
  }
  if (!(stop_clearance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: stop_clearance must be >= 0");
  }
  if (!(stop_horizon > 0.0)) {
    throw std::invalid_argument("AutopilotParams: stop_horizon must be > 0");
  }
  if (!(swarm_filter_radius >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: swarm_filter_radius must be >= 0");
  }
  if (!(brake_clearance >= 0.0)) {
    throw std::invalid_argument("AutopilotParams: brake_clearance must be >= 0");
  }
}

Autopilot::Autopilot(int id, const formation::Formation& formation, const Eigen::Vector3d& goal_W,
                     const std::vector<Eigen::Vector3d>& start_positions_W, double start_yaw,
                     const AutopilotParams& params, std::uint64_t seed)
    : id_(id),
      formation_(formation),
      goal_W_(goal_W),
      hover_W_(start_positions_W),
      start_yaw_(start_yaw),
      params_(params),
      seed_(seed),
      map_([&] {
        mapping::MapBuilderParams p = params.map;
        p.sender_id = static_cast<std::uint32_t>(id);
        return p;
      }()),
      map_rng_(Rng::ForStream(seed, 0x4d6170ULL + static_cast<std::uint64_t>(id))) {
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

std::vector<std::uint8_t> Autopilot::OnDepthFrame(double t, const Eigen::Vector3d& origin_W,
                                                  std::span<const Eigen::Vector3d> points_W) {
  const double t0 = NowMs();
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
  std::vector<std::uint8_t> bytes = map_.OnOwnFrame(t, origin_W, kept, &map_rng_);
  last_map_ms_ = NowMs() - t0 + map_.last_reused_ms();
  return bytes;
}

void Autopilot::OnMapMessage(std::span<const std::uint8_t> bytes) {
  const double t0 = NowMs();
  map_.OnMessage(bytes);
  // A walk taken from a shared memo counts as if done here: the figure is this UAV's cost.
  last_map_ms_ = NowMs() - t0 + map_.last_reused_ms();
}

namespace {
// The plan in force at time t: the pending one once its start time has come.
const SwarmPlan* PlanAtImpl(const std::optional<SwarmPlan>& active,
                            const std::optional<SwarmPlan>& pending, double t) {
  if (pending && t >= pending->t_start) return &*pending;
  return active ? &*active : nullptr;
}
}  // namespace

std::vector<std::uint8_t> Autopilot::CheckFlownPlan(double t) {
  if (params_.stop_clearance <= 0.0 || braking_ || goal_reached_) return {};
  const SwarmPlan* plan = PlanAtImpl(active_, pending_, t);
  if (!plan) return {};
  const double cap = params_.stop_clearance;
  // When an agent is already that close (leaving a trunk the swarm braked next to), the limit
  // drops for the whole swarm, as the planner's required clearance does (PlanFormation).
  double closest = cap + kStopSlack;
  for (int j = 0; j < num_agents(); ++j) {
    closest = std::min(closest, map_.grid().OccupiedDistance(AgentReference(j, t).p_W, cap + kStopSlack));
  }
  const double limit = std::min(cap, closest - kStopSlack);  // cap while all are clear
  for (int j = 0; j < num_agents(); ++j) {
    for (double tau = kStopSampleStep; tau <= params_.stop_horizon + 1e-9;
         tau += kStopSampleStep) {
      if (map_.grid().OccupiedDistance(AgentReference(j, t + tau).p_W, cap) < limit) {
        EmergencyStop(t);
        return SerializeStopMessage(static_cast<std::uint32_t>(id_), tick_, t);
      }
    }
  }
  return {};
}

void Autopilot::OnStopMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<StopMessage> m = ParseStopMessage(bytes);
  if (!m || static_cast<int>(m->sender) == id_ || static_cast<int>(m->sender) >= num_agents()) {
    return;
  }
  if (!braking_) EmergencyStop(m->t);
}

void Autopilot::EmergencyStop(double t) {
  std::vector<formation::AgentStartState> starts;
  for (int j = 0; j < num_agents(); ++j) {
    const StartState s = PlannedState(j, t);
    starts.push_back({s.p_W, s.v_W, s.a_W});
  }
  SwarmPlan plan;
  plan.trajectories = formation::BrakingTrajectories(starts, params_.planner);
  plan.t_start = t;
  plan.tick = tick_;
  plan.sender = static_cast<std::uint32_t>(id_);
  plan.cost = std::numeric_limits<double>::infinity();
  active_ = std::move(plan);
  pending_.reset();
  braking_ = true;
  stop_time_ = t;
}

Autopilot::StartState Autopilot::PlannedState(int agent, double t) const {
  const TrackingReference r = AgentReference(agent, t);
  return {r.p_W, r.v_W, r.a_W};
}

TrackingReference Autopilot::AgentReference(int agent, double t) const {
  TrackingReference r;
  const SwarmPlan* plan = PlanAtImpl(active_, pending_, t);
  if (!plan) {
    r.p_W = hover_W_[static_cast<size_t>(agent)];
    r.yaw = start_yaw_;
    return r;
  }
  const formation::UniformBspline& s = plan->trajectories[static_cast<size_t>(agent)];
  const double tau = std::max(0.0, t - plan->t_start);
  if (tau >= s.duration()) {
    r.p_W = s.Position(s.duration());
  } else {
    r.p_W = s.Position(tau);
    r.v_W = s.Velocity(tau);
    r.a_W = s.Acceleration(tau);
    r.j_W = s.Jerk(tau);
  }
  return r;
}

void Autopilot::AdvancePlans(double t) {
  if (pending_ && t >= pending_->t_start) {
    active_ = std::move(pending_);
    pending_.reset();
  }
  if (pending_yaw_ && !pending_yaw_->times.empty() && t >= pending_yaw_->times.front()) {
    active_yaw_ = std::move(pending_yaw_);
    pending_yaw_.reset();
  }
}

double Autopilot::PlannedYaw(double t) const {
  if (active_yaw_ && !active_yaw_->times.empty()) {
    return active_sensing::InterpolateYaw(*active_yaw_, id_, t);
  }
  return start_yaw_;
}

TrackingReference Autopilot::Reference(double t) {
  AdvancePlans(t);
  TrackingReference r = AgentReference(id_, t);
  r.yaw = PlannedYaw(t);
  // Slope of the piecewise-linear yaw plan, limited to what the airframe can follow.
  if (active_yaw_ && active_yaw_->times.size() >= 2) {
    const double h = 1e-3;
    const double ahead = active_sensing::InterpolateYaw(*active_yaw_, id_, t + h);
    const double rate = WrapAngle(ahead - r.yaw) / h;
    r.yaw_rate = std::clamp(rate, -params_.max_yaw_rate, params_.max_yaw_rate);
  }
  return r;
}

std::vector<std::uint8_t> Autopilot::BeginTick(std::uint32_t tick, double t_tick) {
  tick_ = tick;
  tick_t_start_ = t_tick + params_.lead_time;
  tick_states_.clear();
  std::erase_if(candidates_, [&](const formation::FormationCandidate& c) { return c.tick != tick; });
  const StartState own = PlannedState(id_, tick_t_start_);
  tick_states_[id_] = own;
  return SerializeStateMessage(static_cast<std::uint32_t>(id_), tick, tick_t_start_, own.p_W,
                               own.v_W, own.a_W);
}

void Autopilot::OnStateMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<StateMessage> m = ParseStateMessage(bytes);
  if (!m || m->tick != tick_ || static_cast<int>(m->sender) >= num_agents() ||
      static_cast<int>(m->sender) == id_) {
    return;
  }
  tick_states_[static_cast<int>(m->sender)] = StartState{m->p_W, m->v_W, m->a_W};
}

std::vector<std::uint8_t> Autopilot::PlanTick(std::uint32_t tick) {
  CANOPY_CHECK(tick == tick_);
  formation::FormationPlanRequest request;
  request.formation = formation_;
  request.goal_W = goal_W_;
  request.planner_id = static_cast<std::uint32_t>(id_);
  request.t_start = tick_t_start_;
  request.starts = TickStarts();
  request.prior_center_path = PriorCenterPath(tick_t_start_);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const formation::AgentStartState& s : request.starts) centre += s.p_W;
  centre /= static_cast<double>(num_agents());
  if ((centre - goal_W_).norm() < params_.goal_reached_distance) goal_reached_ = true;
  if (goal_reached_) return {};
  const double t0 = NowMs();
  if ((centre - map_centre_W_).head<2>().norm() > params_.recenter_distance) {
    // The window moves in xy only; its height stays at the start's.
    map_centre_W_.head<2>() = centre.head<2>();
    map_.Recenter(map_centre_W_);
  }
  map_.UpdateEsdf();
  last_esdf_ms_ = NowMs() - t0;
  const FlightBandField band(&map_.esdf(), map_centre_W_.z() - params_.band_below,
                             map_centre_W_.z() + params_.band_above, params_.area_min,
                             params_.area_max);
  request.map = &band;
  Rng rng = Rng::ForStream(seed_, (static_cast<std::uint64_t>(tick) << 16) ^
                                      (0x504c414eULL + static_cast<std::uint64_t>(id_)));
  const double t1 = NowMs();
  formation::FormationPlan plan = formation::PlanFormation(request, params_.planner, &rng);
  last_plan_ms_ = NowMs() - t1;
  last_own_plan_ = plan;
  // Only safe results become candidates: an unsafe one is no better than keeping the current
  // plan (or braking, when that has become unsafe too).
  if (plan.trajectories.empty() || plan.status != formation::PlanStatus::kOk ||
      !std::isfinite(plan.cost)) {
    return {};
  }
  formation::FormationCandidate own = formation::MakeFormationCandidate(
      tick, static_cast<std::uint32_t>(id_), plan.cost, plan.trajectories);
  candidates_.push_back(own);
  return formation::SerializeFormationCandidate(own);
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
  candidates_.push_back(std::move(*c));
}

std::vector<Eigen::Vector3d> Autopilot::PriorCenterPath(double t) const {
  std::vector<Eigen::Vector3d> path;
  const SwarmPlan* plan = PlanAtImpl(active_, pending_, t);
  if (!plan || plan->trajectories.empty()) return path;
  const double end = plan->trajectories.front().duration();
  for (double tau = std::max(0.0, t - plan->t_start);; tau += kPriorSampleStep) {
    const double at = std::min(tau, end);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const formation::UniformBspline& s : plan->trajectories) c += s.Position(at);
    path.push_back(c / static_cast<double>(plan->trajectories.size()));
    if (at >= end) break;
  }
  return path;
}

bool Autopilot::ActiveUnsafe(double t) const {
  const SwarmPlan* plan = PlanAtImpl(active_, pending_, t);
  if (!plan) return false;
  for (const formation::UniformBspline& s : plan->trajectories) {
    for (double tau = std::max(0.0, t - plan->t_start); tau <= s.duration(); tau += 0.05) {
      const Eigen::Vector3d p = s.Position(tau);
      if (map_.esdf().InMap(p) && map_.esdf().Distance(p) < params_.brake_clearance) return true;
    }
  }
  return false;
}

std::vector<formation::AgentStartState> Autopilot::TickStarts() const {
  std::vector<formation::AgentStartState> starts;
  for (int j = 0; j < num_agents(); ++j) {
    auto it = tick_states_.find(j);
    const StartState s = it != tick_states_.end() ? it->second : PlannedState(j, tick_t_start_);
    starts.push_back({s.p_W, s.v_W, s.a_W});
  }
  return starts;
}

const active_sensing::YawPlan* Autopilot::LatestYawPlan() const {
  return pending_yaw_ ? &*pending_yaw_ : (active_yaw_ ? &*active_yaw_ : nullptr);
}

void Autopilot::StartBraking() {
  // Every agent brakes to hover from its start state of this tick: under STGO every UAV that
  // holds the same (unsafe) candidates reaches the same decision, so the swarm stops together.
  SwarmPlan plan;
  plan.trajectories = formation::BrakingTrajectories(TickStarts(), params_.planner);
  plan.t_start = tick_t_start_;
  plan.tick = tick_;
  plan.sender = static_cast<std::uint32_t>(id_);
  plan.cost = std::numeric_limits<double>::infinity();
  pending_ = std::move(plan);
  braking_ = true;
}

AdoptResult Autopilot::Adopt(std::uint32_t tick) {
  AdoptResult result;
  std::vector<formation::FormationCandidate> pool;
  for (const auto& c : candidates_) {
    if (c.tick != tick) continue;
    if (params_.consensus == ConsensusMode::kOwnResult && static_cast<int>(c.sender) != id_) continue;
    pool.push_back(c);
  }
  result.num_candidates = static_cast<int>(pool.size());
  if (stop_time_ >= tick_t_start_ - 2.0 * params_.lead_time) {
    // An emergency stop came after this tick began, or up to lead_time before (its message may
    // have reached the others after they sent their start states): the candidates may start
    // from states of the plan that was stopped. Keep braking; a later tick plans from the
    // braked states. Every UAV decides on the sender's stop time, so all alike.
    result.braking = true;
    return result;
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
    pending_ = std::move(plan);
    braking_ = false;
    result.adopted = true;
    result.sender = c.sender;
    result.cost = c.cost;
    return result;
  }
  if (!goal_reached_ && !braking_ && ActiveUnsafe(tick_t_start_)) {
    StartBraking();
    result.braking = true;
  }
  return result;
}

std::optional<active_sensing::YawPlanRequest> Autopilot::MakeYawRequest() const {
  if (!PlanAtImpl(active_, pending_, tick_t_start_)) return std::nullopt;
  active_sensing::YawPlanRequest req;
  const int n = num_agents();
  for (int k = 0; k < params_.yaw_plan_points; ++k) {
    const double t = tick_t_start_ + k * params_.yaw_plan_spacing;
    req.times.push_back(t);
    std::vector<Eigen::Vector3d> p(static_cast<size_t>(n)), v(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const TrackingReference r = AgentReference(i, t);
      p[static_cast<size_t>(i)] = r.p_W;
      v[static_cast<size_t>(i)] = r.v_W;
    }
    req.p_W.push_back(std::move(p));
    req.v_W.push_back(std::move(v));
  }
  const active_sensing::YawPlan* yaw = LatestYawPlan();
  for (int i = 0; i < n; ++i) {
    req.current_yaw.push_back(yaw ? active_sensing::InterpolateYaw(*yaw, i, tick_t_start_)
                                  : WrapAngle(start_yaw_));
  }
  req.camera = params_.camera;
  req.map = &map_.grid();
  return req;
}

void Autopilot::SetYawPlan(const active_sensing::YawPlan& plan) {
  CANOPY_REQUIRE(!plan.times.empty(), "empty yaw plan");
  CANOPY_REQUIRE(static_cast<int>(plan.yaw.front().size()) == num_agents(),
                 "yaw plan has " << plan.yaw.front().size() << " agents, expected "
                                 << num_agents());
  std::vector<double> current;
  const active_sensing::YawPlan* yaw = LatestYawPlan();
  for (int i = 0; i < num_agents(); ++i) {
    current.push_back(yaw ? active_sensing::InterpolateYaw(*yaw, i, plan.times.front())
                          : WrapAngle(start_yaw_));
  }
  // The first decision time is the plan start; rate-limit from the yaw flown just before it.
  pending_yaw_ = active_sensing::RateLimitYaw(plan, current, plan.times.front() - params_.lead_time,
                                              params_.max_yaw_rate);
}

}  // namespace canopy::planner
