#include "vehicles/network.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/check.h"
#include "common/rng_streams.h"

namespace canopy::vehicles {

const char* ChannelName(Channel channel) {
  switch (channel) {
    case Channel::kMap: return "map";
    case Channel::kConsensus: return "consensus";
    case Channel::kDpso: return "dpso";
    case Channel::kState: return "state";
  }
  return "unknown";
}

void NetworkParams::Validate() const {
  auto fail = [](const char* field, double value, const char* what) {
    throw std::invalid_argument(std::string("NetworkParams: ") + field + " = " +
                                std::to_string(value) + ": " + what);
  };
  if (!std::isfinite(latency_s) || latency_s < 0.0) fail("latency_s", latency_s, "must be >= 0");
  if (!std::isfinite(jitter_s) || jitter_s < 0.0) fail("jitter_s", jitter_s, "must be >= 0");
  if (!(loss_probability >= 0.0 && loss_probability <= 1.0)) {
    fail("loss_probability", loss_probability, "must be in [0, 1]");
  }
  if (!std::isfinite(range_m) || range_m < 0.0) fail("range_m", range_m, "must be >= 0");
}

Network::Network(int num_nodes, const NetworkParams& params, std::uint64_t seed)
    : num_nodes_(num_nodes), params_(params), rng_(Rng::ForStream(seed, rng_streams::kNetwork)) {
  CANOPY_REQUIRE(num_nodes >= 1, "num_nodes = " << num_nodes << " must be >= 1");
  params_.Validate();
  stats_.resize(static_cast<size_t>(num_nodes));
}

void Network::Broadcast(int sender, Channel channel, double t, std::vector<std::uint8_t> bytes,
                        const std::vector<Eigen::Vector3d>& positions_W) {
  CANOPY_REQUIRE(sender >= 0 && sender < num_nodes_, "sender = " << sender << " out of range");
  CANOPY_REQUIRE(params_.range_m == 0.0 || static_cast<int>(positions_W.size()) == num_nodes_,
                 "positions_W needs one position per node when range_m > 0");
  ChannelStats& s = stats_[static_cast<size_t>(sender)][static_cast<int>(channel)];
  s.messages_sent += 1;
  s.bytes_sent += static_cast<std::int64_t>(bytes.size());
  auto shared = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  for (int r = 0; r < num_nodes_; ++r) {
    if (r == sender) continue;
    // Draw loss and jitter for every receiver, so the stream of draws does not depend on
    // positions or outcomes.
    const bool lost_by_model = rng_.Bernoulli(params_.loss_probability);
    const double delay = params_.latency_s + params_.jitter_s * rng_.Uniform();
    bool out_of_range = false;
    if (params_.range_m > 0.0) {
      out_of_range = (positions_W[static_cast<size_t>(r)] - positions_W[static_cast<size_t>(sender)])
                         .norm() > params_.range_m;
    }
    if (lost_by_model || out_of_range) {
      s.losses += 1;
      continue;
    }
    Delivery d;
    d.sender = sender;
    d.receiver = r;
    d.channel = channel;
    d.t_sent = t;
    d.t_delivered = t + delay;
    d.bytes = shared;
    queue_.push(Pending{d.t_delivered, next_order_++, std::move(d)});
  }
}

void Network::AddExternalTraffic(int sender, Channel channel, std::int64_t bytes) {
  CANOPY_REQUIRE(sender >= 0 && sender < num_nodes_, "sender = " << sender << " out of range");
  CANOPY_REQUIRE(bytes >= 0, "bytes = " << bytes << " must be >= 0");
  stats_[static_cast<size_t>(sender)][static_cast<int>(channel)].bytes_sent += bytes;
}

std::vector<Delivery> Network::Deliver(double t) {
  std::vector<Delivery> out;
  while (!queue_.empty() && queue_.top().t_delivered <= t) {
    Delivery d = queue_.top().delivery;
    queue_.pop();
    stats_[static_cast<size_t>(d.sender)][static_cast<int>(d.channel)].deliveries += 1;
    out.push_back(std::move(d));
  }
  return out;
}

const ChannelStats& Network::stats(int sender, Channel channel) const {
  CANOPY_REQUIRE(sender >= 0 && sender < num_nodes_, "sender = " << sender << " out of range");
  return stats_[static_cast<size_t>(sender)][static_cast<int>(channel)];
}

double Network::BandwidthKbps(int sender, Channel channel, double duration_s) const {
  CANOPY_REQUIRE(duration_s > 0.0, "duration_s = " << duration_s << " must be > 0");
  return 8.0 * static_cast<double>(stats(sender, channel).bytes_sent) / duration_s / 1000.0;
}

}  // namespace canopy::vehicles
