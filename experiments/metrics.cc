#include "experiments/metrics.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/check.h"
#include "planner/formation/formation_distortion.h"

namespace canopy::experiments {
namespace {

using nlohmann::json;

json Opt(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

json Timing(const TimingStats& s) {
  return {{"median", Opt(s.Median())},
          {"p95", Opt(s.Percentile(0.95))},
          {"max", Opt(s.Max())},
          {"count", s.samples_ms.size()}};
}

// A time-out is judged over the last kStallWindow of the trial: closer to the goal by less than
// kStallProgress is a stall, more is too slow.
constexpr double kStallWindow = 10.0;    // s
constexpr double kStallProgress = 1.0;   // m

const char* CollisionCause(const Collision& c, const CollisionContext& x) {
  switch (c.kind) {
    case CollisionKind::kUavContact:
    case CollisionKind::kUavProximity:
      return "uav_collision";
    case CollisionKind::kGround:
      return "ground_collision";
    case CollisionKind::kObstacle:
      break;
  }
  return x.braking ? "collision_braking" : "collision_tracking";
}

// Distance of the flying UAVs' centroid to the goal at a record step (empty when all crashed).
std::optional<double> CentroidDistance(const RecordStep& step, const Eigen::Vector3d& goal_W) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int n = 0;
  for (const UavSample& s : step.uavs) {
    if (s.crashed) continue;
    c += s.state.p_W;
    ++n;
  }
  if (n == 0) return std::nullopt;
  return (c / n - goal_W).norm();
}

FailureCause TimeOutCause(const TrialRecord& r) {
  FailureCause f;
  f.t_s = r.sim_time_s;
  const double from = r.sim_time_s - kStallWindow;
  std::optional<double> start, end;
  for (const RecordStep& step : *r.steps) {
    if (!start && step.t >= from) start = CentroidDistance(step, r.goal_W);
    end = CentroidDistance(step, r.goal_W);
  }
  f.distance_to_goal_m = end;
  if (start && end) f.progress_m = *start - *end;
  if (r.events) {
    for (const Event& e : *r.events) {
      if (e.t < from) continue;
      f.failed_solves += e.type == EventType::kPlanStatus ? 1 : 0;
      f.held_ticks += (e.type == EventType::kNoCandidate || e.type == EventType::kBrake) ? 1 : 0;
    }
  }
  f.cause = f.progress_m && *f.progress_m >= kStallProgress ? "too_slow" : "stalled";
  return f;
}

// Why an unsuccessful trial failed: its first collision, a crash without one (a non-finite
// state), or a time-out.
FailureCause DiagnoseFailure(const TrialRecord& r, const Metrics& m) {
  if (r.collision_list && !r.collision_list->empty()) {
    const Collision& c = r.collision_list->front();
    const CollisionContext x = r.collision_context && !r.collision_context->empty()
                                   ? r.collision_context->front()
                                   : CollisionContext{};
    FailureCause f;
    f.cause = CollisionCause(c, x);
    f.t_s = c.t;
    f.uav = c.uav;
    f.other_uav = c.other_uav;
    f.obstacle = c.obstacle;
    f.planned_clearance_m = x.planned_clearance_m;
    f.reference_clearance_m = x.reference_clearance_m;
    f.true_clearance_m = x.true_clearance_m;
    f.tracking_error_m = x.tracking_error_m;
    return f;
  }
  if (!m.crashed_agents.empty()) {
    FailureCause f;
    f.cause = "non_finite_state";
    f.uav = m.crashed_agents.front();
    if (r.events) {
      for (const Event& e : *r.events) {
        if (e.type == EventType::kCrash && e.agent == f.uav) {
          f.t_s = e.t;
          break;
        }
      }
    }
    return f;
  }
  return TimeOutCause(r);
}

json FailureJson(const std::optional<FailureCause>& f) {
  if (!f) return nullptr;
  json j = {{"cause", f->cause}, {"t_s", f->t_s}};
  auto id = [](int v) { return v >= 0 ? json(v) : json(nullptr); };
  j["uav"] = id(f->uav);
  j["other_uav"] = id(f->other_uav);
  j["obstacle"] = id(f->obstacle);
  j["planned_clearance_m"] = Opt(f->planned_clearance_m);
  j["reference_clearance_m"] = Opt(f->reference_clearance_m);
  j["true_clearance_m"] = Opt(f->true_clearance_m);
  j["tracking_error_m"] = Opt(f->tracking_error_m);
  j["progress_m"] = Opt(f->progress_m);
  j["distance_to_goal_m"] = Opt(f->distance_to_goal_m);
  j["failed_solves"] = f->failed_solves;
  j["held_ticks"] = f->held_ticks;
  return j;
}

}  // namespace

std::optional<double> TimingStats::Percentile(double q) const {
  if (samples_ms.empty()) return std::nullopt;
  std::vector<double> s = samples_ms;
  std::sort(s.begin(), s.end());
  // Nearest-rank percentile.
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(s.size())));
  return s[std::min(s.size() - 1, rank == 0 ? 0 : rank - 1)];
}

double MedianOf(std::vector<double> values) {
  CANOPY_REQUIRE(!values.empty(), "the median of no values");
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::optional<double> TimingStats::Median() const {
  if (samples_ms.empty()) return std::nullopt;
  return MedianOf(samples_ms);
}

std::optional<double> TimingStats::Max() const {
  if (samples_ms.empty()) return std::nullopt;
  return *std::max_element(samples_ms.begin(), samples_ms.end());
}

Metrics ComputeMetrics(const TrialRecord& r) {
  Metrics m;
  m.scenario = r.scenario;
  m.seed = r.seed;
  m.collisions = r.collisions;
  m.crashed_agents = r.crashed_agents;
  m.sim_time_s = r.sim_time_s;
  m.wall_time_s = r.wall_time_s;
  m.gmm_fit = r.mission.gmm_fit;
  m.occupancy_insert = r.mission.occupancy_insert;
  m.esdf_update = r.mission.esdf_update;
  m.formation_plan = r.mission.formation_plan;
  m.dpso = r.mission.dpso;
  m.bandwidth_map_kbps = r.mission.bandwidth_map_kbps;
  m.bandwidth_consensus_kbps = r.mission.bandwidth_consensus_kbps;
  m.bandwidth_dpso_kbps = r.mission.bandwidth_dpso_kbps;
  m.bandwidth_total_kbps = r.mission.bandwidth_total_kbps;
  m.fov_overlap_rate_planned_mean = r.mission.fov_overlap_rate_planned_mean;
  const size_t n = r.arrival_time_s.size();
  std::vector<double> path(n, 0.0);
  std::vector<Eigen::Vector3d> last(n, Eigen::Vector3d::Zero());
  double sq_tracking = 0.0;
  std::int64_t tracking_samples = 0;
  double min_clearance = 1e300;
  planner::formation::FormationDistortionStats e_dist;
  double overlap_sum = 0.0;
  std::int64_t overlap_samples = 0;
  bool first = true;
  for (const RecordStep& step : *r.steps) {
    if (r.has_goal) {
      e_dist.Add(step.e_dist);
      overlap_sum += step.fov_overlap;
      overlap_samples += 1;
    }
    for (const UavSample& s : step.uavs) {
      const size_t a = static_cast<size_t>(s.agent);
      if (first) last[a] = s.state.p_W;  // the path starts at the first record
      if (s.crashed) continue;
      path[a] += (s.state.p_W - last[a]).norm();
      last[a] = s.state.p_W;
      sq_tracking += (s.state.p_W - s.reference.p_W).squaredNorm();
      tracking_samples += 1;
      min_clearance = std::min(min_clearance, world_gen::DistanceToObstacles(*r.world, s.state.p_W) -
                                                  r.collision_radius);
    }
    first = false;
  }
  double total_path = 0.0;
  for (double p : path) total_path += p;
  m.path_length_m = total_path / static_cast<double>(n);
  if (tracking_samples > 0) {
    m.tracking_rms_m = std::sqrt(sq_tracking / static_cast<double>(tracking_samples));
  }
  if (min_clearance < 1e299) m.min_clearance_m = min_clearance;
  const bool no_crash = m.crashed_agents.empty() && m.collisions == 0;
  const double t = r.sim_time_s;
  if (r.has_goal) {
    bool all_arrived = true;
    double last_arrival = 0.0;
    for (const std::optional<double>& at : r.arrival_time_s) {
      all_arrived &= at.has_value();
      last_arrival = std::max(last_arrival, at.value_or(0.0));
    }
    m.reached_goal = all_arrived;
    m.success = all_arrived && no_crash;
    m.flight_time_s = all_arrived ? last_arrival : t;
    m.mean_speed_mps = *m.path_length_m / *m.flight_time_s;
    if (e_dist.count() > 0) {
      m.e_dist_mean = e_dist.mean();
      m.e_dist_max = e_dist.max();
    }
    if (overlap_samples > 0) m.fov_overlap_rate_mean = overlap_sum / overlap_samples;
    if (!no_crash) {
      m.failure_reason = "crash";
    } else if (!all_arrived) {
      m.failure_reason = "time limit before all UAVs reached the goal";
    }
  } else {
    // Reference missions have no goal: success means no crash over the whole time limit.
    m.flight_time_s = t;
    m.mean_speed_mps = t > 0.0 ? total_path / static_cast<double>(n) / t : 0.0;
    m.success = no_crash;
    if (!no_crash) m.failure_reason = "crash";
  }
  if (!m.success) m.failure = DiagnoseFailure(r, m);
  return m;
}

std::string MetricsToJson(const Metrics& m, bool include_wall_time) {
  json j;
  j["scenario"] = m.scenario;
  j["seed"] = m.seed;
  j["success"] = m.success;
  j["reached_goal"] = m.reached_goal;
  j["collisions"] = m.collisions;
  j["crashed_agents"] = m.crashed_agents;
  j["flight_time_s"] = Opt(m.flight_time_s);
  j["mean_speed_mps"] = Opt(m.mean_speed_mps);
  j["path_length_m"] = Opt(m.path_length_m);
  j["e_dist_mean"] = Opt(m.e_dist_mean);
  j["e_dist_max"] = Opt(m.e_dist_max);
  j["min_clearance_m"] = Opt(m.min_clearance_m);
  j["fov_overlap_rate_mean"] = Opt(m.fov_overlap_rate_mean);
  j["fov_overlap_rate_planned_mean"] = Opt(m.fov_overlap_rate_planned_mean);
  j["tracking_rms_m"] = Opt(m.tracking_rms_m);
  j["bandwidth_kbps"] = {{"map", Opt(m.bandwidth_map_kbps)},
                         {"consensus", Opt(m.bandwidth_consensus_kbps)},
                         {"dpso", Opt(m.bandwidth_dpso_kbps)},
                         {"total", Opt(m.bandwidth_total_kbps)}};
  if (include_wall_time) {
    j["timing_ms"] = {{"gmm_fit", Timing(m.gmm_fit)},
                      {"occupancy_insert", Timing(m.occupancy_insert)},
                      {"esdf_update", Timing(m.esdf_update)},
                      {"formation_plan", Timing(m.formation_plan)},
                      {"dpso", Timing(m.dpso)}};
  }
  j["sim_time_s"] = m.sim_time_s;
  if (include_wall_time) {
    j["wall_time_s"] = m.wall_time_s;
    j["real_time_factor"] = m.wall_time_s > 0.0 ? json(m.sim_time_s / m.wall_time_s) : json(nullptr);
  }
  j["failure_reason"] = m.failure_reason.empty() ? json(nullptr) : json(m.failure_reason);
  j["failure"] = FailureJson(m.failure);
  return j.dump(2) + "\n";
}

}  // namespace canopy::experiments
