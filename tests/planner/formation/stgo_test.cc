#include "planner/formation/stgo.h"

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <set>

#include "common/random.h"
#include "tests/planner/wire_properties.h"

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

wire_testing::RoundTrip CandidateRoundTrip() {
  return wire_testing::MakeRoundTrip(ParseFormationCandidate, SerializeFormationCandidate);
}

void PutU32(std::vector<std::uint8_t>* bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*bytes)[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

TEST(Stgo, SerializeRoundTripsExactly) {
  const FormationCandidate c = MakeCandidate(42, 3, 17.25, 6, 20);
  const std::vector<std::uint8_t> bytes = SerializeFormationCandidate(c);
  EXPECT_EQ(bytes.size(), 36u + 24u * 6u * 20u);
  const wire::Parsed<FormationCandidate> parsed = ParseFormationCandidate(bytes);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(*parsed, c);
  // Little-endian: tick 42 in bytes 4..7, sender 3 in 8..11, 6 agents in 20..23, 20 points in
  // 24..27, cost 17.25 = 0x4031400000000000 in 12..19.
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 12),
            (std::vector<std::uint8_t>{'F', 'C', kFormationCandidateVersion, 0, 42, 0, 0, 0, 3, 0,
                                       0, 0}));
  EXPECT_EQ(bytes[18], 0x31);
  EXPECT_EQ(bytes[19], 0x40);
  EXPECT_EQ(bytes[20], 6);
  EXPECT_EQ(bytes[24], 20);
}

TEST(Stgo, MalformedBytesHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SerializeFormationCandidate(MakeCandidate(1, 2, 3.0));
  auto code_of = [](const std::vector<std::uint8_t>& b) {
    const wire::Parsed<FormationCandidate> p = ParseFormationCandidate(b);
    EXPECT_FALSE(p.ok());
    if (p.ok()) return wire::ErrorCode::kBadValue;
    EXPECT_EQ(p.error().message.rfind("ParseFormationCandidate: ", 0), 0u) << p.error().message;
    return p.error().code;
  };
  auto corrupt = [&](size_t at, std::uint8_t value) {
    std::vector<std::uint8_t> b = good;
    b[at] = value;
    return code_of(b);
  };
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(code_of(longer), wire::ErrorCode::kBadSize);
  EXPECT_EQ(corrupt(0, 'X'), wire::ErrorCode::kBadMagic);
  EXPECT_EQ(corrupt(2, 9), wire::ErrorCode::kBadVersion);
  EXPECT_EQ(corrupt(3, 1), wire::ErrorCode::kBadValue);                   // reserved
  EXPECT_EQ(corrupt(23, 0xFF), wire::ErrorCode::kBadSize);                // huge num_agents
  EXPECT_EQ(corrupt(24, 3), wire::ErrorCode::kBadSize);                   // num_control_points < 4
  EXPECT_EQ(corrupt(35, 0xFF), wire::ErrorCode::kBadValue);               // dt becomes NaN
  EXPECT_EQ(corrupt(good.size() - 1, 0xFF), wire::ErrorCode::kBadValue);  // last coordinate NaN
  // Counts that declare more points than there are bytes, at the limits of the ranges.
  std::vector<std::uint8_t> b = good;
  PutU32(&b, 20, 1024);
  PutU32(&b, 24, 100000);
  EXPECT_EQ(code_of(b), wire::ErrorCode::kTruncated);
  PutU32(&b, 20, 1025);
  EXPECT_EQ(code_of(b), wire::ErrorCode::kBadSize);
  PutU32(&b, 20, 1);
  PutU32(&b, 24, 100001);
  EXPECT_EQ(code_of(b), wire::ErrorCode::kBadSize);
  PutU32(&b, 20, 0);
  PutU32(&b, 24, 6);
  EXPECT_EQ(code_of(b), wire::ErrorCode::kBadSize);
  // One agent fewer with a matching length is a valid candidate.
  b = std::vector<std::uint8_t>(good.begin(), good.end() - 24 * 6);
  PutU32(&b, 20, 3);
  const wire::Parsed<FormationCandidate> fewer = ParseFormationCandidate(b);
  ASSERT_TRUE(fewer.ok()) << fewer.error().message;
  EXPECT_EQ(fewer->num_agents, 3);
  EXPECT_EQ(SerializeFormationCandidate(*fewer), b);
}

TEST(Stgo, EveryTruncationIsRejected) {
  wire_testing::ExpectEveryTruncationRejected(
      CandidateRoundTrip(), SerializeFormationCandidate(MakeCandidate(1, 2, 3.0)));
}

TEST(Stgo, RandomBytesAreRejectedOrParseExactly) {
  const std::vector<std::uint8_t> good =
      SerializeFormationCandidate(MakeCandidate(1, 2, 3.0, 1, 4));
  ASSERT_EQ(good.size(), 36u + 96u);
  // Prefix only: random counts almost never match the length. The whole header: random
  // coordinates behind it are mostly valid.
  wire_testing::Tally prefix = wire_testing::ExpectRandomBytesRejectedOrExact(
      CandidateRoundTrip(), good, /*keep=*/4, {0, 3, 4, 35, 36, 131, 132, 133},
      /*max_length=*/400, /*seed=*/21, /*num_trials=*/4500);
  EXPECT_GT(prefix.rejected, 4000);
  wire_testing::Tally header = wire_testing::ExpectRandomBytesRejectedOrExact(
      CandidateRoundTrip(), good, /*keep=*/36, {131, 132, 133},
      /*max_length=*/200, /*seed=*/22, /*num_trials=*/3000);
  EXPECT_GT(header.accepted, 200);
  EXPECT_GT(header.rejected, 1000);
}

TEST(Stgo, SingleByteCorruptionsAreRejectedOrParseExactly) {
  const wire_testing::Tally tally = wire_testing::ExpectSingleByteCorruptionsRejectedOrExact(
      CandidateRoundTrip(), SerializeFormationCandidate(MakeCandidate(1, 2, 3.0)));
  EXPECT_GE(tally.rejected, 4 * 255);  // magic, version, reserved
  EXPECT_GT(tally.accepted, 0);        // tick, sender, cost, coordinates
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
        ASSERT_TRUE(parsed.ok()) << parsed.error().message;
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
