#include "vehicles/network.h"

#include <gtest/gtest.h>

#include <cmath>

namespace canopy::vehicles {
namespace {

TEST(NetworkTest, DeliversToEveryOtherNodeAfterLatency) {
  NetworkParams p;
  p.latency_s = 0.01;
  p.jitter_s = 0.0;
  Network net(3, p, 1);
  net.Broadcast(1, Channel::kMap, 0.5, std::vector<std::uint8_t>(100, 7));
  EXPECT_TRUE(net.Deliver(0.5099).empty());
  const auto got = net.Deliver(0.51);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].receiver, 0);
  EXPECT_EQ(got[1].receiver, 2);
  for (const Delivery& d : got) {
    EXPECT_EQ(d.sender, 1);
    EXPECT_DOUBLE_EQ(d.t_delivered, 0.51);
    EXPECT_EQ(d.bytes->size(), 100u);
  }
  EXPECT_EQ(net.stats(1, Channel::kMap).bytes_sent, 100);
  EXPECT_EQ(net.stats(1, Channel::kMap).deliveries, 2);
  EXPECT_EQ(net.stats(1, Channel::kDpso).bytes_sent, 0);
  // 100 bytes over 2 s = 0.4 kbps.
  EXPECT_NEAR(net.BandwidthKbps(1, Channel::kMap, 2.0), 0.4, 1e-12);
}

TEST(NetworkTest, OrdersByDeliveryTimeThenSendOrder) {
  NetworkParams p;
  p.latency_s = 0.01;
  p.jitter_s = 0.0;
  Network net(2, p, 1);
  net.Broadcast(0, Channel::kMap, 0.0, {1});
  net.Broadcast(0, Channel::kMap, 0.0, {2});
  net.Broadcast(1, Channel::kDpso, -0.005, {3});
  const auto got = net.Deliver(1.0);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ((*got[0].bytes)[0], 3);
  EXPECT_EQ((*got[1].bytes)[0], 1);
  EXPECT_EQ((*got[2].bytes)[0], 2);
}

TEST(NetworkTest, LossRateMatchesBernoulli) {
  NetworkParams p;
  p.loss_probability = 0.3;
  Network net(2, p, 5);
  const int n = 20000;
  for (int i = 0; i < n; ++i) net.Broadcast(0, Channel::kConsensus, 0.0, {0});
  const double delivered = static_cast<double>(net.Deliver(1.0).size());
  const double expected = 0.7 * n;
  EXPECT_NEAR(delivered, expected, 4.0 * std::sqrt(n * 0.3 * 0.7));
  EXPECT_EQ(net.stats(0, Channel::kConsensus).losses + static_cast<long>(delivered), n);
}

TEST(NetworkTest, RangeLimitDropsFarReceivers) {
  NetworkParams p;
  p.range_m = 5.0;
  Network net(3, p, 5);
  const std::vector<Eigen::Vector3d> pos = {{0, 0, 0}, {4, 0, 0}, {6, 0, 0}};
  net.Broadcast(0, Channel::kMap, 0.0, {0}, pos);
  const auto got = net.Deliver(1.0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].receiver, 1);
  EXPECT_THROW(net.Broadcast(0, Channel::kMap, 0.0, {0}), std::invalid_argument);
}

TEST(NetworkTest, SameSeedSameDeliveries) {
  NetworkParams p;
  p.loss_probability = 0.5;
  p.jitter_s = 0.01;
  auto run = [&](std::uint64_t seed) {
    Network net(4, p, seed);
    for (int i = 0; i < 50; ++i) net.Broadcast(i % 4, Channel::kMap, 0.01 * i, {static_cast<std::uint8_t>(i)});
    std::vector<std::pair<int, double>> out;
    for (const auto& d : net.Deliver(10.0)) out.emplace_back(d.receiver * 1000 + (*d.bytes)[0], d.t_delivered);
    return out;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(NetworkTest, RejectsBadParams) {
  NetworkParams p;
  p.loss_probability = 1.5;
  EXPECT_THROW(Network(2, p, 1), std::invalid_argument);
  p = NetworkParams{};
  p.latency_s = -1.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  EXPECT_THROW(Network(0, NetworkParams{}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::vehicles
