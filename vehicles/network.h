#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include "common/random.h"

namespace canopy::vehicles {

/// Logical channels; bytes are counted per sender and channel.
enum class Channel : int { kMap = 0, kConsensus = 1, kDpso = 2, kState = 3 };
inline constexpr int kNumChannels = 4;
/// "map", "consensus", "dpso", "state".
const char* ChannelName(Channel channel);

/// Channel model of the simulated radio, in sim time.
struct NetworkParams {
  double latency_s = 0.005;        ///< Fixed one-way latency, s, >= 0.
  double jitter_s = 0.002;         ///< Extra latency drawn uniformly from [0, jitter_s], s, >= 0.
  double loss_probability = 0.0;   ///< Independent (Bernoulli) loss per packet and receiver, [0, 1].
  double range_m = 0.0;            ///< Packets beyond this sender-receiver distance are lost, m;
                                   ///< 0 = unlimited. >= 0.
  void Validate() const;
};

/// A payload as handed to a receiver.
struct Delivery {
  int sender = 0;
  int receiver = 0;
  Channel channel = Channel::kMap;
  double t_sent = 0.0;
  double t_delivered = 0.0;
  std::shared_ptr<const std::vector<std::uint8_t>> bytes;  ///< Shared by all receivers.
};

/// Counters of one sender on one channel.
struct ChannelStats {
  std::int64_t messages_sent = 0;    ///< Broadcasts made.
  std::int64_t bytes_sent = 0;       ///< Payload bytes broadcast (counted once per broadcast).
  std::int64_t deliveries = 0;       ///< Packets that reached a receiver.
  std::int64_t losses = 0;           ///< Packets dropped (loss model or range).
};

/// Broadcast network between `num_nodes` UAVs. Every broadcast reaches each other node
/// independently after latency + jitter unless the loss model drops it. Deterministic given the
/// seed and the order of calls.
class Network {
 public:
  Network(int num_nodes, const NetworkParams& params, std::uint64_t seed);

  /// Broadcasts `bytes` from `sender` at sim time `t`. `positions_W` (one per node, or empty when
  /// range is unlimited) are used for the range limit.
  void Broadcast(int sender, Channel channel, double t, std::vector<std::uint8_t> bytes,
                 const std::vector<Eigen::Vector3d>& positions_W = {});

  /// Removes and returns every packet due at or before `t`, ordered by delivery time, then by
  /// send order.
  std::vector<Delivery> Deliver(double t);

  const ChannelStats& stats(int sender, Channel channel) const;
  /// Mean bandwidth of one sender on one channel over `duration_s`, kilobits per second.
  double BandwidthKbps(int sender, Channel channel, double duration_s) const;
  int num_nodes() const { return num_nodes_; }
  const NetworkParams& params() const { return params_; }

 private:
  struct Pending {
    double t_delivered;
    std::uint64_t order;
    Delivery delivery;
    bool operator>(const Pending& other) const {
      return t_delivered != other.t_delivered ? t_delivered > other.t_delivered
                                              : order > other.order;
    }
  };
  int num_nodes_;
  NetworkParams params_;
  Rng rng_;
  std::uint64_t next_order_ = 0;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> queue_;
  std::vector<std::array<ChannelStats, kNumChannels>> stats_;
};

/// One UAV's handle on the network.
class Radio {
 public:
  Radio(Network* network, int node) : network_(network), node_(node) {}
  void Broadcast(Channel channel, double t, std::vector<std::uint8_t> bytes,
                 const std::vector<Eigen::Vector3d>& positions_W = {}) {
    network_->Broadcast(node_, channel, t, std::move(bytes), positions_W);
  }
  int node() const { return node_; }

 private:
  Network* network_;
  int node_;
};

}  // namespace canopy::vehicles
