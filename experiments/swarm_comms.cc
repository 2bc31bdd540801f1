#include "experiments/swarm_comms.h"

#include "common/rng_streams.h"
#include "planner/swarm_messages.h"

namespace canopy::experiments {

SwarmComms::SwarmComms(const std::vector<std::unique_ptr<planner::Autopilot>>& autopilots,
                       const vehicles::NetworkParams& params, std::uint64_t seed,
                       const planner::mapping::OccupancyGridParams& grid)
    : autopilots_(autopilots),
      network_(static_cast<int>(autopilots.size()), params, seed),
      seed_(seed),
      scans_(grid) {}

void SwarmComms::Broadcast(int sender, vehicles::Channel channel, double t,
                           std::vector<std::uint8_t> bytes, const std::vector<SimUav>& uavs) {
  std::vector<Eigen::Vector3d> positions;
  if (network_.params().range_m > 0.0) {
    for (const SimUav& u : uavs) positions.push_back(u.vehicle->state().p_W);
  }
  network_.Broadcast(sender, channel, t, std::move(bytes), positions);
}

void SwarmComms::Deliver(double t, const std::vector<SimUav>& uavs, TimingStats* insert_ms) {
  for (const vehicles::Delivery& d : network_.Deliver(t)) {
    if (uavs[static_cast<size_t>(d.receiver)].crashed) continue;
    planner::Autopilot& r = *autopilots_[static_cast<size_t>(d.receiver)];
    const std::span<const std::uint8_t> bytes(*d.bytes);
    switch (d.channel) {
      case vehicles::Channel::kMap:
        insert_ms->Add(scans_.Insert(bytes, &r).map_ms);
        break;
      case vehicles::Channel::kState:
        r.OnStateMessage(bytes);
        break;
      case vehicles::Channel::kConsensus:
        if (planner::IsStopMessage(bytes)) {
          r.OnStopMessage(bytes);
        } else if (planner::IsDeclineMessage(bytes)) {
          r.OnDeclineMessage(bytes);
        } else {
          r.OnCandidateMessage(bytes);
        }
        break;
      case vehicles::Channel::kDpso:
        break;  // exchanged inside the planning tick (DpsoLinks)
    }
  }
}

planner::active_sensing::DpsoDeliveryFn SwarmComms::DpsoLinks(std::uint32_t tick) const {
  // Shared, so that every copy of the function draws from the one generator.
  auto loss = std::make_shared<Rng>(Rng::ForStream(seed_, rng_streams::kDpsoLoss + tick));
  const double p_loss = network_.params().loss_probability;
  return [loss, p_loss](int, int, int) { return !loss->Bernoulli(p_loss); };
}

void SwarmComms::AddDpsoTraffic(std::int64_t bytes) {
  for (int i = 0; i < network_.num_nodes(); ++i) {
    network_.AddExternalTraffic(i, vehicles::Channel::kDpso, bytes);
  }
}

double SwarmComms::MeanKbps(vehicles::Channel channel, double duration_s) const {
  double sum = 0.0;
  for (int i = 0; i < network_.num_nodes(); ++i) {
    sum += duration_s > 0.0 ? network_.BandwidthKbps(i, channel, duration_s) : 0.0;
  }
  return sum / network_.num_nodes();
}

}  // namespace canopy::experiments
