#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "experiments/metrics.h"
#include "experiments/scan_memo.h"
#include "experiments/sim_uav.h"
#include "planner/active_sensing/dpso.h"
#include "planner/autopilot.h"
#include "vehicles/network.h"

namespace canopy::experiments {

/// The swarm's radio links in a trial: the simulated network, and the routing of what arrives
/// to each UAV's onboard stack by channel (map messages, start states, candidates and stops).
/// DPSO's group bests are exchanged inside a planning tick (DpsoLinks), over the same loss
/// model.
class SwarmComms {
 public:
  /// The UAVs' maps share the walks of received scans (they run in one process; ScanMemo), for
  /// maps with these grid params.
  SwarmComms(const std::vector<std::unique_ptr<planner::Autopilot>>& autopilots,
             const vehicles::NetworkParams& params, std::uint64_t seed,
             const planner::mapping::OccupancyGridParams& grid);

  /// Broadcasts from UAV `sender`; `uavs` gives the positions for a limited range.
  void Broadcast(int sender, vehicles::Channel channel, double t, std::vector<std::uint8_t> bytes,
                 const std::vector<SimUav>& uavs);
  /// Hands every message due at t to its receiver (crashed receivers drop theirs); each map
  /// message's insert time goes to `insert_ms`.
  void Deliver(double t, const std::vector<SimUav>& uavs, TimingStats* insert_ms);

  /// Whether each DPSO group best of planning tick `tick` arrives: the network's loss
  /// probability, drawn from the tick's own stream of the trial seed.
  planner::active_sensing::DpsoDeliveryFn DpsoLinks(std::uint32_t tick) const;
  /// Counts a DPSO exchange's bytes: `bytes` broadcast by every UAV.
  void AddDpsoTraffic(std::int64_t bytes);

  /// Mean bandwidth per UAV on `channel` over `duration_s`, kbps.
  double MeanKbps(vehicles::Channel channel, double duration_s) const;

 private:
  const std::vector<std::unique_ptr<planner::Autopilot>>& autopilots_;
  vehicles::Network network_;
  std::uint64_t seed_;
  ScanMemo scans_;
};

}  // namespace canopy::experiments
