#include "experiments/metrics.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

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

}  // namespace

std::optional<double> TimingStats::Percentile(double q) const {
  if (samples_ms.empty()) return std::nullopt;
  std::vector<double> s = samples_ms;
  std::sort(s.begin(), s.end());
  // Nearest-rank percentile.
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(s.size())));
  return s[std::min(s.size() - 1, rank == 0 ? 0 : rank - 1)];
}

std::optional<double> TimingStats::Median() const {
  if (samples_ms.empty()) return std::nullopt;
  std::vector<double> s = samples_ms;
  std::sort(s.begin(), s.end());
  const size_t n = s.size();
  return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

std::optional<double> TimingStats::Max() const {
  if (samples_ms.empty()) return std::nullopt;
  return *std::max_element(samples_ms.begin(), samples_ms.end());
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
  return j.dump(2) + "\n";
}

}  // namespace canopy::experiments
