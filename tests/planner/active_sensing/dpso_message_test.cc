#include "planner/active_sensing/dpso_message.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/random.h"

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
  const DpsoParseResult r = ParseDpsoBest(bytes);
  ASSERT_EQ(r.status, DpsoParseStatus::kOk);
  EXPECT_EQ(r.message.sender, 3);
  EXPECT_EQ(r.message.origin, 1);
  EXPECT_EQ(r.message.plan_id, m.plan_id);
  EXPECT_EQ(r.message.k_index, 4);
  EXPECT_EQ(r.message.cost, m.cost);
  EXPECT_EQ(r.message.theta, m.theta);
}

TEST(DpsoMessageTest, RoundTripFloat32WithinFloatPrecision) {
  const DpsoBestMessage m = Sample();
  const std::vector<std::uint8_t> bytes = SerializeDpsoBest(m, DpsoYawEncoding::kFloat32);
  EXPECT_EQ(bytes.size(), 46u);
  const DpsoParseResult r = ParseDpsoBest(bytes);
  ASSERT_EQ(r.status, DpsoParseStatus::kOk);
  EXPECT_EQ(r.message.cost, m.cost);  // The cost stays float64.
  for (std::size_t i = 0; i < m.theta.size(); ++i) {
    EXPECT_NEAR(r.message.theta[i], m.theta[i], 1e-6);
    EXPECT_EQ(r.message.theta[i], static_cast<double>(static_cast<float>(m.theta[i])));
  }
}

TEST(DpsoMessageTest, RejectsMalformedBytesWithoutReadingPastThem) {
  const std::vector<std::uint8_t> good = SerializeDpsoBest(Sample(), DpsoYawEncoding::kFloat64);
  // Every truncation.
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
    const DpsoParseResult r = ParseDpsoBest(cut);
    EXPECT_NE(r.status, DpsoParseStatus::kOk) << n;
    EXPECT_EQ(r.status, n < 30 ? DpsoParseStatus::kTooShort : DpsoParseStatus::kSizeMismatch);
  }
  // One extra byte.
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(ParseDpsoBest(longer).status, DpsoParseStatus::kSizeMismatch);
  std::vector<std::uint8_t> bad = good;
  bad[0] ^= 0xFF;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kBadMagic);
  bad = good;
  bad[4] = 9;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kBadVersion);
  bad = good;
  bad[5] = 2;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kBadEncoding);
  // A yaw count that promises more than is there.
  bad = good;
  bad[12] = 0xFF;
  bad[13] = 0xFF;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kSizeMismatch);
  // N = 0 with a matching length.
  bad.assign(good.begin(), good.begin() + 30);
  bad[12] = 0;
  bad[13] = 0;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kBadValue);
  // A NaN yaw and an out-of-range yaw.
  bad = good;
  for (int b = 0; b < 8; ++b) bad[30 + b] = 0xFF;
  EXPECT_EQ(ParseDpsoBest(bad).status, DpsoParseStatus::kBadValue);
  DpsoBestMessage wide = Sample();
  wide.theta[0] = 4.0;
  EXPECT_EQ(ParseDpsoBest(SerializeDpsoBest(wide, DpsoYawEncoding::kFloat64)).status,
            DpsoParseStatus::kBadValue);
  // Random garbage never parses as a message and never crashes.
  Rng rng(1);
  for (int n = 0; n < 2000; ++n) {
    std::vector<std::uint8_t> junk(rng.UniformIndex(100));
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng.UniformIndex(256));
    EXPECT_NE(ParseDpsoBest(junk).status, DpsoParseStatus::kOk);
  }
}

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
