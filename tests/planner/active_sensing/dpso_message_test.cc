#include "planner/active_sensing/dpso_message.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/random.h"
#include "tests/planner/wire_properties.h"

namespace canopy::planner::active_sensing {
namespace {

DpsoBestMessage Sample() {
  DpsoBestMessage m;
  m.sender = 3;
  m.origin = 1;
  m.plan_id = 0x0123456789ABCDEFULL;
  m.k_index = 4;
  m.cost = -1.2345678901234;
  m.theta = {0.1, -std::numbers::pi, 3.14159, -0.7};
  return m;
}

TEST(DpsoMessageTest, RoundTripFloat64IsExact) {
  const DpsoBestMessage m = Sample();
  const std::vector<std::uint8_t> bytes = SerializeDpsoBest(m, DpsoYawEncoding::kFloat64);
  EXPECT_EQ(bytes.size(), 62u);
  EXPECT_EQ(bytes.size(), DpsoBestMessageSize(4, DpsoYawEncoding::kFloat64));
  const wire::Parsed<DpsoBestMessage> r = ParseDpsoBest(bytes);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->sender, 3);
  EXPECT_EQ(r->origin, 1);
  EXPECT_EQ(r->plan_id, m.plan_id);
  EXPECT_EQ(r->k_index, 4);
  EXPECT_EQ(r->cost, m.cost);
  EXPECT_EQ(r->theta, m.theta);
}

TEST(DpsoMessageTest, RoundTripFloat32WithinFloatPrecision) {
  const DpsoBestMessage m = Sample();
  const std::vector<std::uint8_t> bytes = SerializeDpsoBest(m, DpsoYawEncoding::kFloat32);
  EXPECT_EQ(bytes.size(), 46u);
  const wire::Parsed<DpsoBestMessage> r = ParseDpsoBest(bytes);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->cost, m.cost);  // The cost stays float64.
  for (std::size_t i = 0; i < m.theta.size(); ++i) {
    EXPECT_NEAR(r->theta[i], m.theta[i], 1e-6);
    EXPECT_EQ(r->theta[i], static_cast<double>(static_cast<float>(m.theta[i])));
  }
}

TEST(DpsoMessageTest, LayoutIsLittleEndianAndFixed) {
  const std::vector<std::uint8_t> b = SerializeDpsoBest(Sample(), DpsoYawEncoding::kFloat32);
  // Magic u32 0x42535044 ("DPSB"), version, encoding, sender, origin, k_index, N, plan_id.
  EXPECT_EQ(
      std::vector<std::uint8_t>(b.begin(), b.begin() + 22),
      (std::vector<std::uint8_t>{'D', 'P', 'S', 'B',  1,    1,    3,    0,    1,    0,    4,
                                 0,   4,   0,   0xEF, 0xCD, 0xAB, 0x89, 0x67, 0x45, 0x23, 0x01}));
  // theta[1] = -pi as float32 is 0xC0490FDB.
  EXPECT_EQ(std::vector<std::uint8_t>(b.begin() + 34, b.begin() + 38),
            (std::vector<std::uint8_t>{0xDB, 0x0F, 0x49, 0xC0}));
}

TEST(DpsoMessageTest, MalformedBytesHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SerializeDpsoBest(Sample(), DpsoYawEncoding::kFloat64);
  auto code_of = [](std::span<const std::uint8_t> b) {
    const wire::Parsed<DpsoBestMessage> r = ParseDpsoBest(b);
    EXPECT_FALSE(r.ok());
    if (r.ok()) return wire::ErrorCode::kBadValue;
    EXPECT_EQ(r.error().message.rfind("ParseDpsoBest: ", 0), 0u) << r.error().message;
    return r.error().code;
  };
  // One extra byte.
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(code_of(longer), wire::ErrorCode::kBadSize);
  std::vector<std::uint8_t> bad = good;
  bad[0] ^= 0xFF;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadMagic);
  bad = good;
  bad[4] = 9;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadVersion);
  bad = good;
  bad[5] = 2;  // unknown yaw encoding
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadValue);
  // A float32 encoding byte on float64 yaws: the length no longer matches.
  bad = good;
  bad[5] = 1;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadSize);
  // A yaw count that promises more than is there.
  bad = good;
  bad[12] = 0xFF;
  bad[13] = 0xFF;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kTruncated);
  // N = 0 with a matching length.
  bad.assign(good.begin(), good.begin() + 30);
  bad[12] = 0;
  bad[13] = 0;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadValue);
  // A NaN cost, a NaN yaw and an out-of-range yaw.
  bad = good;
  for (int b = 0; b < 8; ++b) bad[22 + b] = 0xFF;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadValue);
  bad = good;
  for (int b = 0; b < 8; ++b) bad[30 + b] = 0xFF;
  EXPECT_EQ(code_of(bad), wire::ErrorCode::kBadValue);
  DpsoBestMessage wide = Sample();
  wide.theta[0] = 4.0;
  EXPECT_EQ(code_of(SerializeDpsoBest(wide, DpsoYawEncoding::kFloat64)),
            wire::ErrorCode::kBadValue);
  // Within 1e-6 of pi still parses.
  wide.theta[0] = std::numbers::pi + 0.5e-6;
  EXPECT_TRUE(ParseDpsoBest(SerializeDpsoBest(wide, DpsoYawEncoding::kFloat64)).ok());
}

// Parse, then serialise with the encoding the bytes announce.
wire_testing::RoundTrip BestRoundTrip() {
  return [](std::span<const std::uint8_t> bytes) -> wire::Parsed<std::vector<std::uint8_t>> {
    const wire::Parsed<DpsoBestMessage> m = ParseDpsoBest(bytes);
    if (!m) return m.error();
    return SerializeDpsoBest(*m,
                             bytes[5] == 1 ? DpsoYawEncoding::kFloat32 : DpsoYawEncoding::kFloat64);
  };
}

class DpsoMessageEncodingTest : public ::testing::TestWithParam<DpsoYawEncoding> {};

TEST_P(DpsoMessageEncodingTest, EveryTruncationIsRejected) {
  wire_testing::ExpectEveryTruncationRejected(BestRoundTrip(),
                                              SerializeDpsoBest(Sample(), GetParam()));
}

TEST_P(DpsoMessageEncodingTest, RandomBytesAreRejectedOrParseExactly) {
  const std::vector<std::uint8_t> good = SerializeDpsoBest(Sample(), GetParam());
  const std::size_t n = good.size();
  // Prefix only (magic, version, encoding): random yaw counts almost never match.
  const wire_testing::Tally prefix = wire_testing::ExpectRandomBytesRejectedOrExact(
      BestRoundTrip(), good, /*keep=*/6, {0, 4, 6, 29, 30, n - 1, n, n + 1},
      /*max_length=*/120, /*seed=*/31, /*num_trials=*/4500);
  EXPECT_GT(prefix.rejected, 4000);
  // The whole header but the cost (with N = 4): random yaws are mostly out of range, float32
  // ones less so.
  std::vector<std::uint8_t> header = good;
  header.resize(22);
  const wire_testing::Tally tail = wire_testing::ExpectRandomBytesRejectedOrExact(
      BestRoundTrip(), header, /*keep=*/22, {n - 1, n, n + 1}, /*max_length=*/120,
      /*seed=*/32, /*num_trials=*/3000);
  EXPECT_GT(tail.rejected, 1000);
  // Random bytes with a valid header and small yaws (|y| < pi) are all valid.
  Rng rng(33);
  wire_testing::Tally valid;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> b = good;
    for (std::size_t i = 6; i < 22; ++i) b[i] = static_cast<std::uint8_t>(rng.NextU64());
    b[12] = 4;  // N = 4
    b[13] = 0;
    for (std::size_t i = 22; i < n; ++i) b[i] = static_cast<std::uint8_t>(rng.NextU64());
    // Clear the top exponent bits of the cost and of every yaw: finite, below 2 in magnitude.
    b[29] &= 0xBF;
    const std::size_t per = GetParam() == DpsoYawEncoding::kFloat32 ? 4 : 8;
    for (std::size_t at = 30; at < n; at += per) b[at + per - 1] &= 0xBF;
    EXPECT_TRUE(wire_testing::CheckOne(BestRoundTrip(), b, &valid));
  }
  EXPECT_EQ(valid.accepted, 2000);
}

TEST_P(DpsoMessageEncodingTest, SingleByteCorruptionsAreRejectedOrParseExactly) {
  const wire_testing::Tally tally = wire_testing::ExpectSingleByteCorruptionsRejectedOrExact(
      BestRoundTrip(), SerializeDpsoBest(Sample(), GetParam()));
  EXPECT_GE(tally.rejected, 5 * 255);  // magic and version
  EXPECT_GT(tally.accepted, 0);        // sender, origin, k_index, plan_id, cost
}

INSTANTIATE_TEST_SUITE_P(BothEncodings, DpsoMessageEncodingTest,
                         ::testing::Values(DpsoYawEncoding::kFloat64, DpsoYawEncoding::kFloat32));

TEST(DpsoMessageTest, SerializeRejectsBadFields) {
  DpsoBestMessage m = Sample();
  m.theta.clear();
  EXPECT_THROW(SerializeDpsoBest(m, DpsoYawEncoding::kFloat64), std::invalid_argument);
  m = Sample();
  m.sender = 70000;
  EXPECT_THROW(SerializeDpsoBest(m, DpsoYawEncoding::kFloat64), std::invalid_argument);
  m = Sample();
  m.cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SerializeDpsoBest(m, DpsoYawEncoding::kFloat64), std::invalid_argument);
  m = Sample();
  m.theta[1] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(SerializeDpsoBest(m, DpsoYawEncoding::kFloat32), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
