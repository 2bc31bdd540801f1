#include "planner/formation/stgo.h"

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <set>

#include "common/random.h"

namespace canopy::planner::formation {
namespace {

FormationCandidate MakeCandidate(std::uint32_t tick, std::uint32_t sender, double cost,
                                 int agents = 4, int points = 6) {
  FormationCandidate c;
  c.tick = tick;
  c.sender = sender;
  c.cost = cost;
  c.num_agents = agents;
  c.num_control_points = points;
  c.dt = 0.3;
  for (int k = 0; k < agents * points; ++k) {
    c.control_points.emplace_back(0.1 * k + sender, -0.2 * k, 1.0 + 0.01 * tick);
  }
  return c;
}

TEST(Stgo, SerializeRoundTripsExactly) {
  const FormationCandidate c = MakeCandidate(42, 3, 17.25, 6, 20);
  const std::vector<std::uint8_t> bytes = SerializeFormationCandidate(c);
  EXPECT_EQ(bytes.size(), 36u + 24u * 6u * 20u);
  std::string error;
  const std::optional<FormationCandidate> parsed = ParseFormationCandidate(bytes, &error);
  ASSERT_TRUE(parsed.has_value()) << error;
  EXPECT_EQ(*parsed, c);
  // Little-endian: tick 42 in bytes 4..7.
  EXPECT_EQ(bytes[4], 42);
  EXPECT_EQ(bytes[5], 0);
}

TEST(Stgo, RejectsMalformedBytes) {
  const std::vector<std::uint8_t> good = SerializeFormationCandidate(MakeCandidate(1, 2, 3.0));
  std::string error;
  // Every truncation and one extra byte.
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_FALSE(ParseFormationCandidate(cut, &error).has_value()) << n;
  }
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_FALSE(ParseFormationCandidate(longer, &error).has_value());
  auto corrupt = [&](size_t at, std::uint8_t value) {
    std::vector<std::uint8_t> b = good;
    b[at] = value;
    return ParseFormationCandidate(b, &error).has_value();
  };
  EXPECT_FALSE(corrupt(0, 'X'));                 // magic
  EXPECT_FALSE(corrupt(2, 9));                   // version
  EXPECT_FALSE(corrupt(3, 1));                   // reserved
  EXPECT_FALSE(corrupt(23, 0xFF));               // huge num_agents
  EXPECT_FALSE(corrupt(24, 3));                  // num_control_points < 4 (and length mismatch)
  EXPECT_FALSE(corrupt(35, 0xFF));               // dt becomes NaN
  EXPECT_FALSE(corrupt(good.size() - 1, 0xFF));  // last coordinate NaN
  EXPECT_NE(error.find("ParseFormationCandidate"), std::string::npos);
  // Random garbage never crashes and never parses as a different length.
  canopy::Rng rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> b = good;
    for (int k = 0; k < 3; ++k)
      b[rng.UniformIndex(b.size())] = static_cast<std::uint8_t>(rng.NextU64());
    const auto p = ParseFormationCandidate(b, nullptr);
    if (p) {
      EXPECT_EQ(SerializeFormationCandidate(*p), b);
    }
  }
}

TEST(Stgo, SelectsTheLowestCostWithDeterministicTies) {
  std::vector<FormationCandidate> c = {
      MakeCandidate(5, 3, 10.0),
      MakeCandidate(5, 1, 8.0),
      MakeCandidate(5, 2, 8.0),
      MakeCandidate(4, 0, 1.0),
      MakeCandidate(5, 0, std::numeric_limits<double>::quiet_NaN()),
      MakeCandidate(5, 4, -std::numeric_limits<double>::infinity())};
  const std::optional<size_t> best = SelectLowestCost(c, 5);
  ASSERT_TRUE(best.has_value());
  EXPECT_EQ(c[*best].sender, 1u);  // ties 8.0: lowest sender; tick 4 and non-finite ignored
  std::swap(c[1], c[2]);
  EXPECT_EQ(c[*SelectLowestCost(c, 5)].sender, 1u);  // order does not matter
  EXPECT_EQ(c[*SelectLowestCost(c, 4)].sender, 0u);
  EXPECT_FALSE(SelectLowestCost(c, 6).has_value());
  EXPECT_FALSE(SelectLowestCost({}, 5).has_value());
}

// Lossy network: each of N UAVs broadcasts its candidate; each link drops it with probability
// p. Every UAV holds its own plus what it received and adopts SelectLowestCost. UAVs holding
// the same set adopt the same candidate, which is the set's minimum.
TEST(Stgo, LossyDeliveryUavsWithTheSameCandidatesAgree) {
  canopy::Rng rng(17);
  constexpr int kUavs = 6;
  int agreements = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<FormationCandidate> sent;
    for (int u = 0; u < kUavs; ++u) {
      // Coarse costs so that ties occur.
      sent.push_back(MakeCandidate(trial, u, std::floor(rng.Uniform(0.0, 4.0))));
      // Candidates are delivered as bytes.
    }
    std::map<std::set<int>, std::uint32_t> adopted_by_set;
    for (int r = 0; r < kUavs; ++r) {
      std::vector<FormationCandidate> held;
      std::set<int> senders;
      for (int s = 0; s < kUavs; ++s) {
        if (s != r && rng.Bernoulli(0.4)) continue;  // lost
        const auto parsed = ParseFormationCandidate(SerializeFormationCandidate(sent[s]));
        ASSERT_TRUE(parsed.has_value());
        held.push_back(*parsed);
        senders.insert(s);
      }
      // Receivers see candidates in different orders.
      for (size_t k = held.size(); k > 1; --k) std::swap(held[k - 1], held[rng.UniformIndex(k)]);
      const std::optional<size_t> pick = SelectLowestCost(held, trial);
      ASSERT_TRUE(pick.has_value());  // its own candidate at least
      for (const FormationCandidate& h : held) {
        EXPECT_TRUE(held[*pick].cost < h.cost ||
                    (held[*pick].cost == h.cost && held[*pick].sender <= h.sender));
      }
      auto [it, inserted] = adopted_by_set.emplace(senders, held[*pick].sender);
      if (!inserted) {
        EXPECT_EQ(it->second, held[*pick].sender);
        ++agreements;
      }
    }
  }
  EXPECT_GT(agreements, 10);  // the property was exercised
}

TEST(Stgo, CandidateToTrajectoriesAndBack) {
  const FormationCandidate c = MakeCandidate(2, 1, 5.0, 3, 7);
  const std::vector<UniformBspline> t = TrajectoriesOf(c);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].control_points().col(2), c.control_points[7 + 2]);
  EXPECT_EQ(MakeFormationCandidate(2, 1, 5.0, t), c);
}

}  // namespace
}  // namespace canopy::planner::formation
