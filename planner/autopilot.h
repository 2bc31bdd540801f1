#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "planner/active_sensing/yaw_plan.h"
#include "planner/formation/formation.h"
#include "planner/formation/formation_planner.h"
#include "planner/formation/stgo.h"
#include "planner/mapping/map_builder.h"
#include "planner/plan_schedule.h"
#include "planner/safety_monitor.h"
#include "planner/swarm_messages.h"

namespace canopy::planner {

/// How a UAV picks the trajectories it flies after a planning tick.
enum class ConsensusMode {
  kStgo,       ///< Adopt the lowest-cost candidate of all UAVs (the paper's STGO).
  kOwnResult,  ///< Fly its own result (the paper's "GMM only" ablation).
};

/// How a UAV chooses its yaw.
enum class YawPolicy {
  kDpso,      ///< Active sensing: Theta planned by distributed PSO (Sec. IV).
  kVelocity,  ///< The paper's baseline: yaw = velocity heading.
};

/// Configuration of one UAV's onboard stack.
struct AutopilotParams {
  mapping::MapBuilderParams map;                   ///< Mapping and map sharing.
  formation::FormationPlannerParams planner;       ///< Formation motion planning.
  active_sensing::YawPlannerConfig yaw;            ///< Active sensing (DPSO and weights).
  active_sensing::CameraFrustum camera;            ///< The camera the yaw planner reasons about.
  ConsensusMode consensus = ConsensusMode::kStgo;  ///< See ConsensusMode.
  YawPolicy yaw_policy = YawPolicy::kVelocity;     ///< See YawPolicy (the paper's system
                                                   ///< flies kDpso; scenarios name it).
  double lead_time = 0.25;        ///< A tick's plan starts this long after the tick, s, > 0.
  int yaw_plan_points = 3;        ///< m: yaw decision times along the trajectories, >= 1.
  double yaw_plan_spacing = 0.7;  ///< Time between yaw decision times, s, > 0.
  double max_yaw_rate = 1.5;      ///< Yaw reference rate limit, rad/s, > 0.
  /// DPSO's velocity term heads each UAV for its own position this far ahead on the plan (the
  /// mean velocity over [t_k, t_k + yaw_look_ahead]) instead of along its velocity at t_k, as
  /// ego-planner's trajectory server points the camera 1 s ahead: the camera looks into a turn
  /// before the UAV flies it. 0: the velocity at t_k (the paper's f_v); the velocity-yaw
  /// baseline always follows the velocity, s, in [0, 10].
  double yaw_look_ahead = 1.0;
  SafetyParams safety;            ///< Emergency stops and brakes (SafetyMonitor).
  double residual_loss = 0.005;   ///< Candidates, declines and stops go out in as many copies
                                  ///< as bring the packet loss this UAV measures on the start-
                                  ///< state messages (loss_window_ticks) down to this, (0, 1).
  int max_message_copies = 8;     ///< See residual_loss, >= 1.
  int loss_window_ticks = 10;     ///< Ticks over which the loss is measured, >= 1.
  double start_tolerance = 0.05;  ///< A candidate whose agents start farther than this from
                                  ///< the tick's start states (a UAV that flies another plan)
                                  ///< stops the swarm instead of being adopted, m, > 0.
  double goal_reached_distance = 0.5;  ///< Formation centre within this of the goal: no more
                                       ///< planning, m, > 0.
  double band_below = 1.0;        ///< Virtual floor of the planner's distance field this far
                                  ///< below the start height (see FlightBandField), m, > 0.
  double band_above = 1.5;        ///< Virtual ceiling this far above the start height, m, > 0.
  Eigen::Vector2d area_min = Eigen::Vector2d::Constant(-1e9);  ///< Operating area, W xy, m: the
  Eigen::Vector2d area_max = Eigen::Vector2d::Constant(1e9);   ///< planner keeps inside it.
  double swarm_filter_radius = 0.4;  ///< Depth points within this of another agent's planned
                                     ///< position are dropped before fitting (its body is no
                                     ///< obstacle; J_r keeps the agents apart): the 0.3 m
                                     ///< airframe plus tracking error, not more, or trunk
                                     ///< points next to a passing agent go too, m, >= 0.
  /// Where an own result is unsafe for clearance, a virtual post of this radius stands at its
  /// tightest point in the following solves (BlockedPointsField): they look for another gap
  /// instead of failing in the same one. 0: no posts, m, >= 0.
  double blocked_radius = 0.3;
  double blocked_lifetime = 10.0;  ///< A post stands this long, s, > 0.
  int max_blocked_points = 8;      ///< Most posts at once (the oldest goes first), >= 1.
  /// STGO candidates per tick, >= 0 (0: every UAV). A swarm of more UAVs than this solves with
  /// this many of them per tick, drawn afresh each tick (DrawnToSolve); the others decline and
  /// skip the solve and its ESDF update. Every UAV still adopts the lowest-cost candidate, and
  /// a UAV that brakes or found no candidate at its last tick always solves: when it is not
  /// drawn, at cruise speed only (FormationPlanRequest::full_cascade false), a multi-start that
  /// leaves the slower and routed re-solves to the drawn UAVs. The default is the
  /// paper's largest swarm: formations of up to 6 UAVs solve at every UAV as in the paper, and
  /// 16 UAVs stop paying for (and hearing) 16 solves per tick.
  int planners_per_tick = 6;
  double recenter_distance = 2.0; ///< The map window follows the formation centre once it is
                                  ///< this far from the window centre (xy), m, >= 0; a move
                                  ///< recomputes the whole ESDF, so not every tick.
  void Validate() const;
};

/// Whether UAV `id` of `num_agents` is one of the `planners_per_tick` UAVs drawn for `tick`
/// (AutopilotParams::planners_per_tick; all of them when it is 0 or >= num_agents): those with
/// the lowest keys Rng::ForStream(tick, id).NextU64(), ties by id. Every UAV computes the same
/// draw from the tick id alone.
bool DrawnToSolve(int id, int num_agents, std::uint32_t tick, int planners_per_tick);

/// What Adopt did.
struct AdoptResult {
  bool adopted = false;         ///< A new plan was adopted for this tick.
  std::uint32_t sender = 0;     ///< Whose candidate.
  double cost = 0.0;
  int num_candidates = 0;       ///< Candidates held for the tick.
  bool braking = false;         ///< No safe candidate and the current plan was unsafe, or no
                                ///< common choice (below): the whole swarm brakes to hover.
  bool incomplete = false;      ///< A UAV's candidate or decline for the tick did not arrive.
  bool conflict = false;        ///< A candidate starts from other states than this UAV's.
  int num_heard = 0;            ///< UAVs heard for the tick (candidate or decline, own included).
  std::vector<std::uint8_t> stop;  ///< When this UAV decided to brake: the stop message that
                                   ///< makes every other UAV brake alike (broadcast it).
};

/// What an own depth frame gave.
struct FrameResult {
  std::vector<std::uint8_t> message;  ///< Map message to broadcast (empty: nothing to send).
  double map_ms = 0.0;                ///< Wall time of the filter, fit and insert, ms.
};

/// What a received map message did.
struct MapMessageResult {
  bool inserted = false;  ///< False: malformed (counted and ignored), or marks for another window.
  double map_ms = 0.0;    ///< Wall time of the parse, resample and insert, ms.
};

/// What a planning tick's solve gave.
struct SolveResult {
  std::vector<std::uint8_t> candidate;  ///< Candidate to broadcast (empty: none was safe).
  std::vector<std::uint8_t> decline;    ///< Else the decline message to broadcast.
  bool solved = false;     ///< A solve ran (false once the goal is reached, or not drawn).
  double esdf_ms = 0.0;    ///< Wall time of the map update, ms.
  double plan_ms = 0.0;    ///< Wall time of the solve, ms.
};

/// One UAV's onboard autonomy: its map (own depth frames, received map messages),
/// synchronous formation planning with STGO, and its yaw plan. Simulator-agnostic: it sees
/// point clouds, message bytes and times, and returns references and message bytes.
///
/// A planning tick runs in three phases that the caller schedules (with network latency in
/// between): BeginTick (broadcast own start state) -> PlanTick (solve for all agents, broadcast
/// the candidate, or a decline) -> Adopt (lowest cost wins). The plan takes effect lead_time
/// after the tick, so the reference stays continuous. Between ticks CheckFlownPlan (after each
/// own depth frame) and OnStopMessage may stop the whole swarm when the map shows an obstacle
/// ahead.
///
/// The consensus stays common when messages are late or lost: a UAV adopts only when it has
/// heard every UAV for the tick (candidate or decline) and every candidate starts from the
/// tick's start states; otherwise another UAV may adopt a plan it does not know, so it brakes
/// along the plan flown before the tick and broadcasts the stop, which makes every UAV brake
/// along that same plan, even one that hears it after it took up the new plan (all candidates
/// start from that plan's state at the plan start, so the two agree to third order until then).
/// Consensus messages go out in copies against the loss this UAV measures (message_copies).
class Autopilot {
 public:
  /// `start_positions_W`: every agent's start position (formation order); the UAV hovers at its
  /// own until the first plan. `seed` seeds the GMM initialisation and the planner perturbation.
  Autopilot(int id, const formation::Formation& formation, const Eigen::Vector3d& goal_W,
            const std::vector<Eigen::Vector3d>& start_positions_W, double start_yaw,
            const AutopilotParams& params, std::uint64_t seed);

  int id() const { return id_; }
  int num_agents() const { return formation_.num_agents(); }

  // Perception.
  /// Drops the points on other agents (swarm_filter_radius about their planned positions at t),
  /// fits the frame, inserts it with its free rays (MapBuilder::OnOwnFrame); returns the map
  /// message to broadcast.
  FrameResult OnDepthFrame(double t, const Eigen::Vector3d& origin_W,
                           std::span<const Eigen::Vector3d> points_W,
                           std::span<const Eigen::Vector3d> free_ends_W = {});
  /// A received map message (malformed ones are counted and ignored).
  MapMessageResult OnMapMessage(std::span<const std::uint8_t> bytes);
  /// OnMapMessage in two steps (mapping::MapBuilder::ScanMessage and InsertScan), for a
  /// simulator that walks each message once for all UAVs whose windows are at the same place.
  wire::Parsed<mapping::ScanMarks> ScanMapMessage(std::span<const std::uint8_t> bytes) {
    return map_.ScanMessage(bytes);
  }
  MapMessageResult OnMapScan(const mapping::ScanMarks& marks);
  /// Emergency check of the plan being flown against the own map as it is now (new trunks
  /// appear between planning ticks; SafetyMonitor::FlownPlanBlocked): when it fails, every
  /// agent brakes to hover from its planned state at t, and the stop message to broadcast is
  /// returned (empty: nothing found, or already braking). A tick that began before the stop time
  /// plus lead_time adopts nothing.
  std::vector<std::uint8_t> CheckFlownPlan(double t);
  /// A received stop message: brake the same way from the sender's stop time.
  void OnStopMessage(std::span<const std::uint8_t> bytes);

  // Planning tick.
  /// Starts tick `tick` at time t_tick (ids increase from tick to tick, not necessarily by one);
  /// returns the own start-state message to broadcast.
  std::vector<std::uint8_t> BeginTick(std::uint32_t tick, double t_tick);
  void OnStateMessage(std::span<const std::uint8_t> bytes);
  /// Recentres the map, updates the ESDF and solves for all agents; returns the candidate
  /// message to broadcast (none when the goal is reached or no result is safe). A UAV that is
  /// not to solve at this tick (planners_per_tick) declines at once.
  SolveResult PlanTick(std::uint32_t tick);
  void OnCandidateMessage(std::span<const std::uint8_t> bytes);
  void OnDeclineMessage(std::span<const std::uint8_t> bytes);
  /// Whether this UAV takes part in an extra tick beginning at t_tick, between the regular
  /// ones: after an emergency stop that kept the last tick from adopting (or came after it),
  /// once a tick may adopt again (SafetyMonitor::MayAdopt). The swarm then replans from the
  /// brake on the map that stopped it instead of hovering until the next regular tick. One per
  /// stop: a tick that could adopt and found nothing does not ask for another. Every UAV that
  /// heard the same stops decides alike; one that did not stays out, and the others, missing
  /// its candidate, keep braking.
  bool WantsRecoveryTick(double t_tick) const;
  /// Adopts the lowest-cost candidate held for `tick` (ties: lowest sender). Without a safe
  /// candidate, when the flown plan has turned unsafe on the own map, the swarm brakes from the
  /// tick's plan start: an emergency stop at that time, whose message the result carries (the
  /// other UAVs' maps may differ, so each must not decide alone). So it does (under STGO) when
  /// not every UAV was heard or a candidate starts elsewhere (see the class comment).
  AdoptResult Adopt(std::uint32_t tick);
  /// Copies in which to broadcast a consensus message (candidate, decline, stop): 1 on a
  /// lossless link, else the fewest that bring the loss measured over the last
  /// loss_window_ticks ticks' start-state messages down to residual_loss (at most
  /// max_message_copies, which is also the count before the first measurement).
  int message_copies() const;
  /// Copies of a stop message: always max_message_copies. A stop that does not arrive leaves
  /// UAVs on different plans, a window of ticks without a loss proves nothing about the next
  /// message, and at 28 bytes the copies cost next to nothing.
  int stop_copies() const { return params_.max_message_copies; }

  // Yaw.
  /// The yaw planning problem over the plan adopted at the last tick (null map: fill in).
  std::optional<active_sensing::YawPlanRequest> MakeYawRequest() const;
  /// Sets the yaw plan (from DPSO or the velocity policy); it takes effect with the plan.
  void SetYawPlan(const active_sensing::YawPlan& plan);

  /// Reference for the own controller at time t (advances to pending plans whose time came).
  TrackingReference Reference(double t);
  /// Reference of any agent under the plan this UAV flies by (for logging and start states).
  TrackingReference AgentReference(int agent, double t) const;

  /// Diagnostic runs: the map is the truth from now on (mapping::MapBuilder::UseOracle).
  void UseMapOracle(std::shared_ptr<const OccupancyOracle> oracle) {
    map_.UseOracle(std::move(oracle));
  }
  const mapping::MapBuilder& map() const { return map_; }
  const PlanSchedule& schedule() const { return schedule_; }
  const std::optional<formation::FormationPlan>& last_own_plan() const { return last_own_plan_; }
  bool goal_reached() const { return goal_reached_; }
  bool braking() const { return safety_.braking(); }
  const SafetyMonitor& safety() const { return safety_; }
  const AutopilotParams& params() const { return params_; }

 private:
  /// Brakes every agent along the plan flown before t, from t_brake on (>= t), and drops a
  /// pending plan.
  void EmergencyStop(double t, double t_brake);
  /// Every agent's start state of the current tick: received, else from the plan held.
  std::vector<formation::AgentStartState> TickStarts() const;
  /// Drops the points within swarm_filter_radius of another agent's planned position at t.
  std::vector<Eigen::Vector3d> WithoutOtherAgents(double t,
                                                  std::span<const Eigen::Vector3d> points_W) const;

  int id_;
  formation::Formation formation_;
  Eigen::Vector3d goal_W_;
  AutopilotParams params_;
  std::uint64_t seed_;
  mapping::MapBuilder map_;
  Rng map_rng_;
  PlanSchedule schedule_;
  SafetyMonitor safety_;
  /// Places a virtual post at `point` unless it would stand within reach of a start.
  void BlockTightestPoint(const Eigen::Vector3d& point,
                          std::span<const formation::AgentStartState> starts);
  std::optional<formation::FormationPlan> last_own_plan_;
  /// Virtual posts (blocked_radius) and the start times of the ticks that placed them.
  std::vector<Eigen::Vector3d> blocked_points_;
  std::vector<double> blocked_times_;
  std::uint32_t tick_ = 0;
  double tick_t_start_ = 0.0;
  std::map<int, formation::AgentStartState> tick_states_;
  std::vector<formation::FormationCandidate> candidates_;
  std::set<int> heard_;  ///< UAVs whose candidate or decline for tick_ is held (own included).
  /// Other UAVs' start states received per tick, for this tick and the loss_window_ticks
  /// ticks before it (tick ids need not be consecutive).
  std::map<std::uint32_t, int> states_heard_;
  std::map<int, std::optional<StateMessage>> last_states_;  ///< Newest start state per UAV.
  bool goal_reached_ = false;
  bool adopted_last_tick_ = false;  // The last Adopt took a candidate (see planners_per_tick).
  bool esdf_current_ = false;       // The ESDF was updated at this tick's solve.
  Eigen::Vector3d map_centre_W_ = Eigen::Vector3d::Zero();
};

}  // namespace canopy::planner
