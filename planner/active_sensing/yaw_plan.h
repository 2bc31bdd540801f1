#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "common/random.h"
#include "planner/active_sensing/dpso.h"
#include "planner/active_sensing/perception.h"
#include "planner/active_sensing/yaw_cost.h"
#include "planner/map_interfaces.h"

namespace canopy::planner::active_sensing {

/// Input of yaw planning (Sec. IV, Peng et al.): every UAV's camera position and velocity at m
/// equally spaced times t_0..t_{m-1} sampled from the adopted trajectories, the current yaws and
/// the map. Frame W, SI units.
struct YawPlanRequest {
  std::vector<double> times;                      ///< t_0..t_{m-1}, s, strictly increasing, m >= 1.
  std::vector<std::vector<Eigen::Vector3d>> p_W;  ///< [k][i] camera position at t_k, m.
  std::vector<std::vector<Eigen::Vector3d>> v_W;  ///< [k][i] velocity at t_k, m/s.
  std::vector<double> current_yaw;                ///< [i] Theta_{-1}, rad.
  CameraFrustum camera;                           ///< FOV, aspect ratio, max depth.
  const OccupancyQuery* map = nullptr;            ///< Needed by PlanYawsDpso only; not owned.
  /// The airframe's yaw reference rate limit, rad/s, > 0 (infinity: none), and the time from
  /// current_yaw to t_0, s, >= 0: with YawPlannerConfig::reachable_yaws, DPSO chooses each
  /// Theta_k within max_yaw_rate (t_k - t_{k-1}) of Theta_{k-1} (t_{-1} = t_0 - lead_time).
  double max_yaw_rate = std::numeric_limits<double>::infinity();
  double lead_time = 0.0;
  int num_agents() const { return static_cast<int>(current_yaw.size()); }
  int num_times() const { return static_cast<int>(times.size()); }
  /// Throws std::invalid_argument naming the bad field (sizes, order, finiteness). The map is
  /// checked where it is used.
  void Validate() const;
};

/// Settings of the DPSO yaw planner.
struct YawPlannerConfig {
  DpsoParams dpso;         ///< Particle swarm and exchange settings.
  YawCostWeights weights;  ///< Eq. (4) weights.
  double min_speed = 0.1;  ///< Below this horizontal speed f_v ignores a UAV, m/s, >= 0.
  bool use_boost_overlap =
      false;  ///< f_ol by Boost.Geometry (the paper's way) instead of clipping.
  /// Search only the yaws the airframe reaches by each decision time (the request's max_yaw_rate),
  /// so that the plan is flown as chosen; false: the whole circle (the paper's Alg. 1), the rate
  /// limiter then moving each decision as far towards the chosen yaw as it can.
  bool reachable_yaws = true;
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// Yaw of every UAV at the plan's times.
struct YawPlan {
  std::vector<double> times;             ///< s, as in the request.
  std::vector<std::vector<double>> yaw;  ///< [k][i], rad, [-pi, pi).
  double cost = 0.0;                     ///< Sum over k of J_k at the chosen Theta_k (DPSO only).
};

/// The Eq. (4) problem at t_k: caches built at p_W[k][i] with `table` (the map's resolution),
/// Theta_{k-1} = `previous_yaw`. What each UAV's onboard planner builds before its DpsoAgent.
/// The caches come from `columns` when given (read from request.map around every p_W[k][i]),
/// else from EntropyColumns over the p_W[k] when that is Worthwhile, else one by one; caches
/// from columns are taken at the positions snapped to their lattice (within half a cell).
YawCostProblem MakeYawCostProblem(const YawPlanRequest& request, int k,
                                  std::span<const double> previous_yaw,
                                  const YawPlannerConfig& config, const FrustumCellTable& table,
                                  const EntropyColumns* columns = nullptr);

/// Plans Theta_0..Theta_{m-1} sequentially (Theta_{k-1} from the previous k, Theta_{-1} = the
/// current yaws), each by RunDpsoRound with messages delivered per `delivered` and plan id
/// `plan_id`. Agent a builds its problem from `agent_maps[a]` (each UAV its own map; agents that
/// share a map object share one problem, built once; the caches of all times come from one
/// EntropyColumns per map when that is Worthwhile); request.map is not used. The plan is
/// agent 0's final Theta_k (all agents' when the round reaches consensus). `rounds` (optional)
/// gets each k's outcome. Throws std::invalid_argument on a bad request or config, a null map or
/// a table whose camera differs from the request's or whose resolution differs from a map's.
YawPlan PlanYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                     const FrustumCellTable& table,
                     std::span<const OccupancyQuery* const> agent_maps, std::uint64_t plan_id,
                     Rng& rng, const DpsoDeliveryFn& delivered,
                     std::vector<DpsoRoundResult>* rounds = nullptr);

/// As above with `num_agents` agents all on request.map.
YawPlan PlanYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                     const FrustumCellTable& table, int num_agents, std::uint64_t plan_id, Rng& rng,
                     const DpsoDeliveryFn& delivered,
                     std::vector<DpsoRoundResult>* rounds = nullptr);

/// A planning tick's DPSO round of a swarm run together (one process, one map): every agent's
/// particle group on `request`, group bests exchanged as `delivered` decides.
struct SwarmYawRound {
  YawPlan plan;                      ///< The plan every agent takes (see PlanYawsDpso).
  std::int64_t bytes_per_agent = 0;  ///< Bytes each agent broadcast (a broadcast counted once).
};

/// PlanYawsDpso over `num_agents` agents on request.map, with the bytes of the exchange per
/// agent.
SwarmYawRound PlanSwarmYawsDpso(const YawPlanRequest& request, const YawPlannerConfig& config,
                                const FrustumCellTable& table, int num_agents,
                                std::uint64_t plan_id, Rng& rng, const DpsoDeliveryFn& delivered);

/// The paper's baseline "velocity-direction-consistency" policy: yaw = velocity heading at each
/// t_k, holding the previous yaw (t_{k-1}, or the current one) while slower than `min_speed`.
YawPlan VelocityYawPlan(const YawPlanRequest& request, double min_speed = 0.1);

/// Yaw of `agent` at time `t` (s): linear between the plan's times along the shortest angular
/// path, held constant before t_0 and after t_{m-1}. Result in [-pi, pi).
double InterpolateYaw(const YawPlan& plan, int agent, double t);

/// One step of a yaw rate limiter: from `previous` towards `target` (rad) by at most
/// max_yaw_rate dt along the shortest path. Result in [-pi, pi).
double RateLimitYawStep(double previous, double target, double dt, double max_yaw_rate);

/// The plan as the airframe can follow it: starting from `current_yaw` at `t_now` (s, <= t_0),
/// each Theta_k is moved towards the planned one by at most max_yaw_rate (rad/s, > 0) times the
/// time since the previous point. The result has the same times.
YawPlan RateLimitYaw(const YawPlan& plan, std::span<const double> current_yaw, double t_now,
                     double max_yaw_rate);

/// FOV overlap rate of a plan at its k-th time (FovOverlapRate of the projected triangles).
double PlanOverlapRate(const YawPlanRequest& request, const YawPlan& plan, int k);

}  // namespace canopy::planner::active_sensing
