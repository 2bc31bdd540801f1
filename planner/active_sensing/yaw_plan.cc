#include "planner/active_sensing/yaw_plan.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "common/angles.h"
#include "common/check.h"

namespace canopy::planner::active_sensing {

void YawPlanRequest::Validate() const {
  camera.Validate();
  const std::size_t m = times.size();
  const std::size_t n = current_yaw.size();
  CANOPY_REQUIRE(m >= 1, "times must hold at least one time");
  CANOPY_REQUIRE(n >= 1, "current_yaw must hold at least one UAV");
  CANOPY_REQUIRE(p_W.size() == m, "p_W has " << p_W.size() << " times, times has " << m);
  CANOPY_REQUIRE(v_W.size() == m, "v_W has " << v_W.size() << " times, times has " << m);
  for (std::size_t k = 0; k < m; ++k) {
    CANOPY_REQUIRE(std::isfinite(times[k]), "times[" << k << "] is not finite");
    if (k > 0) {
      CANOPY_REQUIRE(times[k] > times[k - 1],
                     "times must increase: times[" << k << "] = " << times[k]);
    }
    CANOPY_REQUIRE(p_W[k].size() == n,
                   "p_W[" << k << "] has " << p_W[k].size() << " UAVs, " << n << " expected");
    CANOPY_REQUIRE(v_W[k].size() == n,
                   "v_W[" << k << "] has " << v_W[k].size() << " UAVs, " << n << " expected");
    for (std::size_t i = 0; i < n; ++i) {
      CANOPY_REQUIRE(p_W[k][i].allFinite(), "p_W[" << k << "][" << i << "] is not finite");
      CANOPY_REQUIRE(v_W[k][i].allFinite(), "v_W[" << k << "][" << i << "] is not finite");
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    CANOPY_REQUIRE(std::isfinite(current_yaw[i]), "current_yaw[" << i << "] is not finite");
  }
  CANOPY_REQUIRE(max_yaw_rate > 0.0, "max_yaw_rate must be > 0 rad/s, got " << max_yaw_rate);
  CANOPY_REQUIRE(std::isfinite(lead_time) && lead_time >= 0.0,
                 "lead_time must be >= 0 s, got " << lead_time);
}

void YawPlannerConfig::Validate() const {
  dpso.Validate();
  weights.Validate();
  CANOPY_REQUIRE(std::isfinite(min_speed) && min_speed >= 0.0,
                 "min_speed must be >= 0 m/s, got " << min_speed);
}

YawCostProblem MakeYawCostProblem(const YawPlanRequest& request, int k,
                                  std::span<const double> previous_yaw,
                                  const YawPlannerConfig& config, const FrustumCellTable& table,
                                  const EntropyColumns* columns) {
  request.Validate();
  config.Validate();
  CANOPY_REQUIRE(request.map != nullptr, "request.map is null");
  CANOPY_REQUIRE(k >= 0 && k < request.num_times(),
                 "k = " << k << " outside [0, " << request.num_times() << ")");
  CANOPY_REQUIRE(static_cast<int>(previous_yaw.size()) == request.num_agents(),
                 "previous_yaw size " << previous_yaw.size() << " != " << request.num_agents());
  const CameraFrustum& c = table.camera();
  CANOPY_REQUIRE(c.horizontal_fov == request.camera.horizontal_fov &&
                     c.aspect_ratio == request.camera.aspect_ratio &&
                     c.max_depth == request.camera.max_depth,
                 "table camera differs from request.camera");
  const std::size_t uk = static_cast<std::size_t>(k);
  const std::vector<Eigen::Vector3d>& cameras = request.p_W[uk];
  std::optional<EntropyColumns> own;
  if (columns == nullptr && EntropyColumns::Worthwhile(table, cameras)) {
    columns = &own.emplace(table, *request.map, cameras);
  }
  std::vector<PerceptionCache> caches;
  caches.reserve(cameras.size());
  for (const Eigen::Vector3d& p : cameras) {
    caches.push_back(columns != nullptr ? columns->Cache(p)
                                        : BuildPerceptionCache(table, *request.map, p));
  }
  return YawCostProblem(request.p_W[uk], CalcVelocityHeadings(request.v_W[uk], config.min_speed),
                        std::vector<double>(previous_yaw.begin(), previous_yaw.end()),
                        std::move(caches), request.camera, table.MeanCellsInFrustum(),
                        config.weights, config.use_boost_overlap);
}

YawPlan PlanYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                     const FrustumCellTable& table,
                     std::span<const OccupancyQuery* const> agent_maps, std::uint64_t plan_id,
                     Rng& rng, const DpsoDeliveryFn& delivered,
                     std::vector<DpsoRoundResult>* rounds) {
  CANOPY_REQUIRE(!agent_maps.empty(), "agent_maps must hold at least one agent");
  for (std::size_t a = 0; a < agent_maps.size(); ++a) {
    CANOPY_REQUIRE(agent_maps[a] != nullptr, "agent_maps[" << a << "] is null");
  }
  // One problem per distinct map, in order of first use.
  std::vector<const OccupancyQuery*> distinct;
  std::vector<std::size_t> problem_of_agent(agent_maps.size());
  for (std::size_t a = 0; a < agent_maps.size(); ++a) {
    const auto it = std::find(distinct.begin(), distinct.end(), agent_maps[a]);
    problem_of_agent[a] = static_cast<std::size_t>(it - distinct.begin());
    if (it == distinct.end()) distinct.push_back(agent_maps[a]);
  }
  if (rounds != nullptr) rounds->clear();
  YawPlan plan;
  plan.times = request.times;
  std::vector<double> previous = request.current_yaw;
  for (double& y : previous) y = WrapAngle(y);
  // Every time's caches from one read of each map, when sharing pays.
  std::vector<Eigen::Vector3d> cameras;
  for (const std::vector<Eigen::Vector3d>& at_k : request.p_W) {
    cameras.insert(cameras.end(), at_k.begin(), at_k.end());
  }
  std::vector<std::optional<EntropyColumns>> columns(distinct.size());
  if (EntropyColumns::Worthwhile(table, cameras)) {
    for (std::size_t d = 0; d < distinct.size(); ++d) {
      columns[d].emplace(table, *distinct[d], cameras);
    }
  }
  for (int k = 0; k < request.num_times(); ++k) {
    std::vector<YawCostProblem> problems;
    problems.reserve(distinct.size());
    for (std::size_t d = 0; d < distinct.size(); ++d) {
      YawPlanRequest view = request;  // Shares everything but the map.
      view.map = distinct[d];
      problems.push_back(MakeYawCostProblem(view, k, previous, config, table,
                                            columns[d] ? &*columns[d] : nullptr));
    }
    std::vector<const DpsoObjective*> objectives;
    for (std::size_t a = 0; a < agent_maps.size(); ++a) {
      objectives.push_back(&problems[problem_of_agent[a]]);
    }
    // The yaws within reach of Theta_{k-1} by t_k.
    const double dt = k == 0 ? request.lead_time
                             : request.times[static_cast<std::size_t>(k)] -
                                   request.times[static_cast<std::size_t>(k) - 1];
    std::optional<DpsoBounds> reach;
    if (config.reachable_yaws && std::isfinite(request.max_yaw_rate) && dt > 0.0) {
      reach.emplace(
          DpsoBounds{previous, std::vector<double>(previous.size(), request.max_yaw_rate * dt)});
    }
    DpsoRoundResult round = RunDpsoRound(objectives, config.dpso, plan_id, k, rng, delivered,
                                         previous, reach ? &*reach : nullptr);
    const DpsoCandidate& chosen = round.final_best.front();
    std::vector<double> theta = chosen.theta;
    for (double& y : theta) y = WrapAngle(y);
    plan.cost += chosen.cost;
    plan.yaw.push_back(theta);
    previous = theta;
    if (rounds != nullptr) rounds->push_back(std::move(round));
  }
  return plan;
}

YawPlan PlanYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                     const FrustumCellTable& table, int num_agents, std::uint64_t plan_id, Rng& rng,
                     const DpsoDeliveryFn& delivered, std::vector<DpsoRoundResult>* rounds) {
  CANOPY_REQUIRE(num_agents >= 1, "num_agents must be >= 1, got " << num_agents);
  CANOPY_REQUIRE(request.map != nullptr, "request.map is null");
  const std::vector<const OccupancyQuery*> maps(static_cast<std::size_t>(num_agents), request.map);
  return PlanYawsDpso(request, config, table, maps, plan_id, rng, delivered, rounds);
}

SwarmYawRound PlanSwarmYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                                const FrustumCellTable& table, int num_agents,
                                std::uint64_t plan_id, Rng& rng, const DpsoDeliveryFn& delivered) {
  std::vector<DpsoRoundResult> rounds;
  SwarmYawRound out;
  out.plan = PlanYawsDpso(request, config, table, num_agents, plan_id, rng, delivered, &rounds);
  std::int64_t bytes = 0;
  for (const DpsoRoundResult& r : rounds) bytes += r.bytes_sent;
  // bytes_sent counts every receiver addressed: a broadcast reaches num_agents - 1 of them.
  out.bytes_per_agent = num_agents > 1 ? bytes / (num_agents - 1) / num_agents : 0;
  return out;
}

YawPlan VelocityYawPlan(const YawPlanRequest& request, double min_speed) {
  request.Validate();
  CANOPY_REQUIRE(std::isfinite(min_speed) && min_speed >= 0.0,
                 "min_speed must be >= 0 m/s, got " << min_speed);
  YawPlan plan;
  plan.times = request.times;
  std::vector<double> previous = request.current_yaw;
  for (double& y : previous) y = WrapAngle(y);
  for (int k = 0; k < request.num_times(); ++k) {
    const VelocityHeadings h =
        CalcVelocityHeadings(request.v_W[static_cast<std::size_t>(k)], min_speed);
    for (std::size_t i = 0; i < previous.size(); ++i) {
      if (h.active[i]) previous[i] = h.heading[i];
    }
    plan.yaw.push_back(previous);
  }
  return plan;
}

double InterpolateYaw(const YawPlan& plan, int agent, double t) {
  CANOPY_REQUIRE(!plan.times.empty() && plan.yaw.size() == plan.times.size(),
                 "plan must hold as many yaw rows as times (" << plan.times.size() << ")");
  CANOPY_REQUIRE(agent >= 0 && static_cast<std::size_t>(agent) < plan.yaw.front().size(),
                 "agent " << agent << " outside [0, " << plan.yaw.front().size() << ")");
  CANOPY_REQUIRE(std::isfinite(t), "t must be finite, got " << t);
  const std::size_t a = static_cast<std::size_t>(agent);
  if (t <= plan.times.front()) return WrapAngle(plan.yaw.front()[a]);
  if (t >= plan.times.back()) return WrapAngle(plan.yaw.back()[a]);
  const auto upper = std::upper_bound(plan.times.begin(), plan.times.end(), t);
  const std::size_t k1 = static_cast<std::size_t>(upper - plan.times.begin());
  const std::size_t k0 = k1 - 1;
  const double s = (t - plan.times[k0]) / (plan.times[k1] - plan.times[k0]);
  const double y0 = plan.yaw[k0][a];
  return WrapAngle(y0 + s * WrapAngle(plan.yaw[k1][a] - y0));
}

double RateLimitYawStep(double previous, double target, double dt, double max_yaw_rate) {
  CANOPY_REQUIRE(std::isfinite(dt) && dt >= 0.0, "dt must be >= 0 s, got " << dt);
  CANOPY_REQUIRE(std::isfinite(max_yaw_rate) && max_yaw_rate > 0.0,
                 "max_yaw_rate must be > 0 rad/s, got " << max_yaw_rate);
  const double step = max_yaw_rate * dt;
  const double error = WrapAngle(target - previous);
  return WrapAngle(previous + std::clamp(error, -step, step));
}

YawPlan RateLimitYaw(const YawPlan& plan, std::span<const double> current_yaw, double t_now,
                     double max_yaw_rate) {
  CANOPY_REQUIRE(!plan.times.empty() && plan.yaw.size() == plan.times.size(),
                 "plan must hold as many yaw rows as times (" << plan.times.size() << ")");
  CANOPY_REQUIRE(current_yaw.size() == plan.yaw.front().size(),
                 "current_yaw size " << current_yaw.size() << " != " << plan.yaw.front().size());
  CANOPY_REQUIRE(std::isfinite(t_now) && t_now <= plan.times.front(),
                 "t_now must be <= times[0] = " << plan.times.front() << ", got " << t_now);
  YawPlan out = plan;
  std::vector<double> previous(current_yaw.begin(), current_yaw.end());
  double t_previous = t_now;
  for (std::size_t k = 0; k < plan.times.size(); ++k) {
    const double dt = plan.times[k] - t_previous;
    for (std::size_t i = 0; i < previous.size(); ++i) {
      previous[i] = RateLimitYawStep(previous[i], plan.yaw[k][i], dt, max_yaw_rate);
    }
    out.yaw[k] = previous;
    t_previous = plan.times[k];
  }
  return out;
}

double PlanOverlapRate(const YawPlanRequest& request, const YawPlan& plan, int k) {
  CANOPY_REQUIRE(k >= 0 && k < request.num_times() && static_cast<std::size_t>(k) < plan.yaw.size(),
                 "k = " << k << " outside the plan");
  const std::size_t uk = static_cast<std::size_t>(k);
  std::vector<FovTriangle> triangles;
  for (std::size_t i = 0; i < request.p_W[uk].size(); ++i) {
    triangles.push_back(MakeFovTriangle(request.p_W[uk][i].head<2>(), plan.yaw[uk][i],
                                        request.camera.horizontal_fov, request.camera.max_depth));
  }
  return FovOverlapRate(triangles);
}

}  // namespace canopy::planner::active_sensing
