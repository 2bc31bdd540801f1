#include "planner/swarm_messages.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "tests/planner/wire_properties.h"

namespace canopy::planner {
namespace {

using wire::ErrorCode;
using wire_testing::MakeRoundTrip;
using wire_testing::RoundTrip;

RoundTrip StateRoundTrip() {
  return MakeRoundTrip(ParseStateMessage, [](const StateMessage& m) {
    return SerializeStateMessage(m.sender, m.tick, m.t, m.p_W, m.v_W, m.a_W);
  });
}

RoundTrip StopRoundTrip() {
  return MakeRoundTrip(ParseStopMessage, [](const StopMessage& m) {
    return SerializeStopMessage(m.sender, m.tick, m.t, m.t_brake);
  });
}

RoundTrip DeclineRoundTrip() {
  return MakeRoundTrip(ParseDeclineMessage, [](const DeclineMessage& m) {
    return SerializeDeclineMessage(m.sender, m.tick, m.t);
  });
}

std::vector<std::uint8_t> SampleState() {
  return SerializeStateMessage(3, 7, 1.25, {1, 2, 3}, {0.5, 0, 0}, {0, 0, -1});
}

void PutF64(std::vector<std::uint8_t>* bytes, std::size_t at, double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int i = 0; i < 8; ++i) (*bytes)[at + i] = static_cast<std::uint8_t>(u >> (8 * i));
}

TEST(StateMessageTest, LayoutIsLittleEndianAndFixed) {
  const std::vector<std::uint8_t> b =
      SerializeStateMessage(0x01020304, 0xA0B0C0D0, 1.0, {2, 0, 0}, {0, 0, 0}, {0, 0, -0.5});
  ASSERT_EQ(b.size(), kStateMessageBytes);
  EXPECT_EQ(std::vector<std::uint8_t>(b.begin(), b.begin() + 12),
            (std::vector<std::uint8_t>{'C', 'S', 'T', 1, 0x04, 0x03, 0x02, 0x01, 0xD0, 0xC0, 0xB0,
                                       0xA0}));
  // t = 1.0 is 0x3FF0000000000000; p_W.x = 2.0 is 0x4000000000000000.
  EXPECT_EQ(b[12 + 6], 0xF0);
  EXPECT_EQ(b[12 + 7], 0x3F);
  EXPECT_EQ(b[20 + 7], 0x40);
  // a_W.z = -0.5 is 0xBFE0000000000000: the last two bytes.
  EXPECT_EQ(b[90], 0xE0);
  EXPECT_EQ(b[91], 0xBF);
}

TEST(StateMessageTest, RoundTripsExactly) {
  const wire::Parsed<StateMessage> m = ParseStateMessage(SampleState());
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->sender, 3u);
  EXPECT_EQ(m->tick, 7u);
  EXPECT_EQ(m->t, 1.25);
  EXPECT_EQ(m->p_W, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(m->v_W, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_EQ(m->a_W, Eigen::Vector3d(0, 0, -1));
}

TEST(StateMessageTest, MalformedBytesHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SampleState();
  auto code_of = [](const std::vector<std::uint8_t>& b) {
    const wire::Parsed<StateMessage> m = ParseStateMessage(b);
    EXPECT_FALSE(m.ok());
    return m.ok() ? ErrorCode::kBadValue : m.error().code;
  };
  std::vector<std::uint8_t> bad = good;
  bad[0] = 'X';
  EXPECT_EQ(code_of(bad), ErrorCode::kBadMagic);
  bad = good;
  bad[3] = 2;
  EXPECT_EQ(code_of(bad), ErrorCode::kBadVersion);
  bad = good;
  bad.push_back(0);
  EXPECT_EQ(code_of(bad), ErrorCode::kBadSize);
  EXPECT_EQ(code_of(SerializeStopMessage(3, 7, 1.25)), ErrorCode::kBadMagic);
  bad = good;
  PutF64(&bad, 12, std::numeric_limits<double>::infinity());  // t
  EXPECT_EQ(code_of(bad), ErrorCode::kBadValue);
  for (std::size_t at = 20; at < kStateMessageBytes; at += 8) {  // each state coordinate
    bad = good;
    PutF64(&bad, at, std::nan(""));
    EXPECT_EQ(code_of(bad), ErrorCode::kBadValue) << at;
  }
}

TEST(StateMessageTest, EveryTruncationIsRejected) {
  wire_testing::ExpectEveryTruncationRejected(StateRoundTrip(), SampleState());
}

TEST(StateMessageTest, RandomBytesAreRejectedOrParseExactly) {
  const wire_testing::Tally tally = wire_testing::ExpectRandomBytesRejectedOrExact(
      StateRoundTrip(), SampleState(), /*keep=*/4, {0, 3, 4, 20, 91, 92, 93, 200},
      /*max_length=*/300, /*seed=*/11, /*num_trials=*/6000);
  // Random payloads behind the right prefix and length are valid states: both paths ran.
  EXPECT_GT(tally.accepted, 100);
  EXPECT_GT(tally.rejected, 4000);
}

TEST(StateMessageTest, SingleByteCorruptionsAreRejectedOrParseExactly) {
  const std::vector<std::uint8_t> good = SampleState();
  const wire_testing::Tally tally =
      wire_testing::ExpectSingleByteCorruptionsRejectedOrExact(StateRoundTrip(), good);
  // The 4 prefix bytes reject every other value; a payload byte changes the value (or makes
  // it non-finite).
  EXPECT_GE(tally.rejected, 4 * 255);
  EXPECT_GT(tally.accepted, 80 * 255);
}

TEST(StopMessageTest, LayoutIsLittleEndianAndFixed) {
  const std::vector<std::uint8_t> b = SerializeStopMessage(2, 0x0100, -2.0, 1.0);
  // Header, t = -2.0 (0xC000000000000000), t_brake = 1.0 (0x3FF0000000000000).
  EXPECT_EQ(b, (std::vector<std::uint8_t>{'C', 'E', 'S', 2, 2, 0, 0, 0, 0x00, 0x01, 0, 0,
                                          0,   0,   0,   0, 0, 0, 0, 0xC0, 0,    0,    0, 0,
                                          0,   0,   0xF0, 0x3F}));
  EXPECT_EQ(b.size(), kStopMessageBytes);
}

TEST(StopMessageTest, RoundTripsExactly) {
  const std::vector<std::uint8_t> bytes = SerializeStopMessage(2, 9, 4.5);
  EXPECT_TRUE(IsStopMessage(bytes));
  const wire::Parsed<StopMessage> m = ParseStopMessage(bytes);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->sender, 2u);
  EXPECT_EQ(m->tick, 9u);
  EXPECT_EQ(m->t, 4.5);
  EXPECT_EQ(m->t_brake, 4.5);  // the three-argument form brakes at once
  const wire::Parsed<StopMessage> later = ParseStopMessage(SerializeStopMessage(2, 9, 4.5, 4.75));
  ASSERT_TRUE(later.ok());
  EXPECT_EQ(later->t_brake, 4.75);
}

TEST(StopMessageTest, MalformedBytesHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SerializeStopMessage(2, 9, 4.5);
  std::vector<std::uint8_t> bad = good;
  PutF64(&bad, 12, std::nan(""));
  EXPECT_EQ(ParseStopMessage(bad).error().code, ErrorCode::kBadValue);
  bad = good;
  PutF64(&bad, 20, 4.0);  // t_brake before t
  EXPECT_EQ(ParseStopMessage(bad).error().code, ErrorCode::kBadValue);
  bad = good;
  PutF64(&bad, 20, std::numeric_limits<double>::infinity());
  EXPECT_EQ(ParseStopMessage(bad).error().code, ErrorCode::kBadValue);
  bad = good;
  bad[3] = 1;  // the first version had no t_brake
  EXPECT_EQ(ParseStopMessage(bad).error().code, ErrorCode::kBadVersion);
  bad = good;
  bad.push_back(0);
  EXPECT_EQ(ParseStopMessage(bad).error().code, ErrorCode::kBadSize);
  EXPECT_EQ(ParseStopMessage(SampleState()).error().code, ErrorCode::kBadMagic);
  EXPECT_EQ(ParseStopMessage(std::span(good.data(), 27)).error().code, ErrorCode::kTruncated);
}

TEST(StopMessageTest, IsStopMessageLooksAtTheMagicOnly) {
  EXPECT_TRUE(IsStopMessage(std::vector<std::uint8_t>{'C', 'E', 'S'}));
  EXPECT_TRUE(IsStopMessage(std::vector<std::uint8_t>{'C', 'E', 'S', 9, 9}));
  EXPECT_FALSE(IsStopMessage(std::vector<std::uint8_t>{'C', 'E'}));
  EXPECT_FALSE(IsStopMessage(std::vector<std::uint8_t>{}));
  // State messages (and candidates, which have their own magic) are not stop messages.
  EXPECT_FALSE(IsStopMessage(SerializeStateMessage(0, 0, 0.0, {}, {}, {})));
  EXPECT_FALSE(IsStopMessage(std::vector<std::uint8_t>{'F', 'C', 1, 0}));
}

TEST(StopMessageTest, EveryTruncationIsRejected) {
  wire_testing::ExpectEveryTruncationRejected(StopRoundTrip(), SerializeStopMessage(2, 9, 4.5));
}

TEST(StopMessageTest, RandomBytesAreRejectedOrParseExactly) {
  const wire_testing::Tally tally = wire_testing::ExpectRandomBytesRejectedOrExact(
      StopRoundTrip(), SerializeStopMessage(2, 9, 4.5), /*keep=*/4, {0, 2, 4, 12, 27, 28, 29, 92},
      /*max_length=*/120, /*seed=*/12, /*num_trials=*/6000);
  EXPECT_GT(tally.accepted, 100);
  EXPECT_GT(tally.rejected, 4000);
}

TEST(StopMessageTest, SingleByteCorruptionsAreRejectedOrParseExactly) {
  const wire_testing::Tally tally = wire_testing::ExpectSingleByteCorruptionsRejectedOrExact(
      StopRoundTrip(), SerializeStopMessage(2, 9, 4.5));
  EXPECT_GE(tally.rejected, 4 * 255);
  EXPECT_GT(tally.accepted, 8 * 255);
}

TEST(DeclineMessageTest, LayoutIsLittleEndianAndFixed) {
  const std::vector<std::uint8_t> b = SerializeDeclineMessage(3, 0x0200, 2.0);
  EXPECT_EQ(b, (std::vector<std::uint8_t>{'C', 'N', 'D', 1, 3, 0, 0, 0, 0x00, 0x02,
                                          0,   0,   0,   0, 0, 0, 0, 0, 0,    0x40}));
  EXPECT_EQ(b.size(), kDeclineMessageBytes);
}

TEST(DeclineMessageTest, RoundTripsAndIsNoStop) {
  const std::vector<std::uint8_t> bytes = SerializeDeclineMessage(1, 4, 3.25);
  EXPECT_TRUE(IsDeclineMessage(bytes));
  EXPECT_FALSE(IsStopMessage(bytes));
  EXPECT_FALSE(IsDeclineMessage(SerializeStopMessage(1, 4, 3.25)));
  const wire::Parsed<DeclineMessage> m = ParseDeclineMessage(bytes);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->sender, 1u);
  EXPECT_EQ(m->tick, 4u);
  EXPECT_EQ(m->t, 3.25);
  EXPECT_EQ(ParseDeclineMessage(SerializeStopMessage(1, 4, 3.25)).error().code,
            ErrorCode::kBadMagic);
  EXPECT_EQ(ParseStopMessage(bytes).error().code, ErrorCode::kBadMagic);
}

TEST(DeclineMessageTest, MalformedAndRandomBytesAreRejectedOrParseExactly) {
  const std::vector<std::uint8_t> good = SerializeDeclineMessage(1, 4, 3.25);
  wire_testing::ExpectEveryTruncationRejected(DeclineRoundTrip(), good);
  std::vector<std::uint8_t> bad = good;
  PutF64(&bad, 12, std::nan(""));
  EXPECT_EQ(ParseDeclineMessage(bad).error().code, ErrorCode::kBadValue);
  const wire_testing::Tally tally = wire_testing::ExpectRandomBytesRejectedOrExact(
      DeclineRoundTrip(), good, /*keep=*/4, {0, 2, 4, 12, 19, 20, 21, 92},
      /*max_length=*/120, /*seed=*/13, /*num_trials=*/4000);
  EXPECT_GT(tally.accepted, 50);
  EXPECT_GT(tally.rejected, 2500);
}

}  // namespace
}  // namespace canopy::planner
