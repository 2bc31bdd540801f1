#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "experiments/crash_monitor.h"
#include "experiments/event_log.h"
#include "experiments/flight_recorder.h"
#include "world_gen/world_description.h"

namespace canopy::experiments {

/// The median of `values` (the mean of the middle two for an even count); throws
/// std::invalid_argument when there are none.
double MedianOf(std::vector<double> values);

/// Wall-time statistics of one kind of onboard call, ms.
struct TimingStats {
  std::vector<double> samples_ms;
  void Add(double ms) { samples_ms.push_back(ms); }
  /// {median, p95, max, count}; null figures when there are no samples.
  std::optional<double> Median() const;
  std::optional<double> Percentile(double q) const;
  std::optional<double> Max() const;
};

/// What only the mission knows of a trial: the onboard stacks' timings and the swarm's traffic
/// (mean per UAV over the trial). Empty for a mission without them.
struct MissionFigures {
  TimingStats gmm_fit, occupancy_insert, esdf_update, formation_plan, dpso;
  std::optional<double> bandwidth_map_kbps;
  std::optional<double> bandwidth_consensus_kbps;
  std::optional<double> bandwidth_dpso_kbps;
  std::optional<double> bandwidth_total_kbps;
  /// Mean FOV overlap rate of the yaw plans at their decision times, on the positions they
  /// were planned for (what the planner chose, against fov_overlap_rate_mean, what was flown).
  std::optional<double> fov_overlap_rate_planned_mean;
};

/// Why a trial failed (metrics.json "failure"): the first collision, or how the swarm ran out
/// of time.
struct FailureCause {
  /// uav_collision | collision_tracking | collision_braking | ground_collision |
  /// non_finite_state | stalled (no progress over the last stall window) | too_slow.
  std::string cause;
  double t_s = 0.0;         ///< Time of the collision, or of the trial's end.
  int uav = -1;             ///< The UAV that collided (-1: none).
  int other_uav = -1;       ///< UAV collisions: the other.
  int obstacle = -1;        ///< Obstacle collisions: its id.
  std::optional<double> planned_clearance_m;    ///< See CollisionContext.
  std::optional<double> reference_clearance_m;  ///< See CollisionContext.
  std::optional<double> true_clearance_m;       ///< See CollisionContext.
  std::optional<double> tracking_error_m;       ///< See CollisionContext.
  std::optional<double> progress_m;  ///< Time outs: how much closer to the goal the formation
                                     ///< centre came over the last stall window, m.
  std::optional<double> distance_to_goal_m;  ///< Time outs: of the formation centre at the end.
  int failed_solves = 0;  ///< Time outs: plan_status events over the stall window.
  int held_ticks = 0;     ///< Time outs: no_candidate and brake events over the stall window.
};

/// Figures of one trial (DESIGN.md's metrics.json). Absent figures stay empty and are written as
/// null, never as a made-up 0.
struct Metrics {
  std::string scenario;
  std::uint64_t seed = 0;
  bool success = false;
  bool reached_goal = false;
  int collisions = 0;
  std::vector<int> crashed_agents;
  std::optional<double> flight_time_s;
  std::optional<double> mean_speed_mps;
  std::optional<double> path_length_m;
  std::optional<double> e_dist_mean;
  std::optional<double> e_dist_max;
  std::optional<double> min_clearance_m;
  std::optional<double> fov_overlap_rate_mean;
  std::optional<double> fov_overlap_rate_planned_mean;  ///< See MissionFigures.
  std::optional<double> tracking_rms_m;  ///< Position RMS to the reference (all UAVs, all samples).
  std::optional<double> bandwidth_map_kbps;
  std::optional<double> bandwidth_consensus_kbps;
  std::optional<double> bandwidth_dpso_kbps;
  std::optional<double> bandwidth_total_kbps;
  TimingStats gmm_fit, occupancy_insert, esdf_update, formation_plan, dpso;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  std::string failure_reason;  ///< Empty on success.
  std::optional<FailureCause> failure;  ///< Empty on success.
};

/// What a trial's figures are computed from: its record and how it ended.
struct TrialRecord {
  std::string scenario;
  std::uint64_t seed = 0;
  bool has_goal = false;                        ///< Formation missions: every UAV must arrive.
  const std::vector<RecordStep>* steps = nullptr;  ///< The flight record, at the record rate.
  std::vector<std::optional<double>> arrival_time_s;  ///< Per UAV; empty when it never arrived.
  int collisions = 0;
  std::vector<int> crashed_agents;              ///< In the order they crashed.
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  const world_gen::WorldDescription* world = nullptr;  ///< For the true clearance.
  double collision_radius = 0.0;                ///< m.
  const std::vector<Collision>* collision_list = nullptr;         ///< In order (may be null).
  const std::vector<CollisionContext>* collision_context = nullptr;  ///< One per collision.
  const std::vector<Event>* events = nullptr;   ///< The event log (may be null).
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();  ///< Formation centre goal.
  MissionFigures mission;                            ///< Timings and bandwidth (Mission::Figures).
};

/// The trial's figures as a pure function of its record.
Metrics ComputeMetrics(const TrialRecord& record);

/// metrics.json text. `include_wall_time` false drops wall-clock figures (for bit-identical
/// comparisons).
std::string MetricsToJson(const Metrics& metrics, bool include_wall_time = true);

}  // namespace canopy::experiments
