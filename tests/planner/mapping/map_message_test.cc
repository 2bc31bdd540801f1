#include "planner/mapping/map_message.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <limits>

#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

MapMessage MakeMessage(int num_components, std::uint64_t seed) {
  Rng rng(seed);
  MapMessage m;
  m.sender = 3;
  m.sequence = 77;
  m.time = 12.345678901234;
  m.sensor_origin = Eigen::Vector3f(-4.5f, 1.25f, 1.0f);
  m.point_count = 50u * static_cast<std::uint32_t>(num_components);
  for (int k = 0; k < num_components; ++k) {
    GmmComponentF c;
    c.weight = 1.0f / static_cast<float>(num_components);
    c.mean = Eigen::Vector3f(static_cast<float>(rng.Uniform(-10, 10)),
                             static_cast<float>(rng.Uniform(-10, 10)),
                             static_cast<float>(rng.Uniform(0, 4)));
    const float a = static_cast<float>(rng.Uniform(0.01, 0.1));
    c.covariance = {a, 0.001f, -0.002f, a * 2.0f, 0.0005f, a * 0.5f};
    m.components.push_back(c);
  }
  return m;
}

// Rewrites the CRC so that a deliberate field change gets past the checksum.
void FixCrc(std::vector<std::uint8_t>* bytes) {
  std::uint32_t crc = Crc32(std::span(*bytes).first(8));
  crc = Crc32(std::span(*bytes).subspan(12), crc);
  for (int i = 0; i < 4; ++i) (*bytes)[8 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

void PutF32(std::vector<std::uint8_t>* bytes, std::size_t offset, float v) {
  const std::uint32_t u = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*bytes)[offset + i] = static_cast<std::uint8_t>(u >> (8 * i));
}

MessageErrorCode CodeOf(std::span<const std::uint8_t> bytes) {
  try {
    ParseMapMessage(bytes);
  } catch (const MessageError& e) {
    return e.code();
  }
  ADD_FAILURE() << "no MessageError";
  return MessageErrorCode::kBadValue;
}

TEST(MapMessageTest, RoundTripsExactlyWithHeaderPlus40BytesPerComponent) {
  for (int k : {0, 1, 5, 16, 32}) {
    const MapMessage m = MakeMessage(k, 10 + k);
    const std::vector<std::uint8_t> bytes = SerializeMapMessage(m);
    EXPECT_EQ(bytes.size(), kMessageHeaderBytes + 40u * k);
    EXPECT_EQ(kMessageHeaderBytes, 48u);
    const MapMessage back = ParseMapMessage(bytes);
    EXPECT_EQ(back, m);
    EXPECT_EQ(SerializeMapMessage(back), bytes);
  }
}

TEST(MapMessageTest, LittleEndianLayout) {
  const MapMessage m = MakeMessage(1, 1);
  const std::vector<std::uint8_t> b = SerializeMapMessage(m);
  EXPECT_EQ(b[0], 'C');
  EXPECT_EQ(b[3], 'M');
  EXPECT_EQ(b[4], kMessageVersion);
  EXPECT_EQ(b[5], static_cast<std::uint8_t>(MessageType::kGmm));
  EXPECT_EQ(b[12], 3);  // sender, low byte first
  EXPECT_EQ(b[13], 0);
  EXPECT_EQ(b[16], 77);  // sequence
  double t = 0.0;
  std::memcpy(&t, &b[20], 8);
  EXPECT_EQ(t, m.time);
  float w = 0.0f;
  std::memcpy(&w, &b[48], 4);
  EXPECT_EQ(w, m.components[0].weight);
}

TEST(MapMessageTest, RawCloudRoundTripsWith12BytesPerPoint) {
  RawCloudMessage m;
  m.sender = 1;
  m.sequence = 2;
  m.time = 0.5;
  m.sensor_origin = Eigen::Vector3f(1, 2, 3);
  Rng rng(4);
  for (int i = 0; i < 1000; ++i) {
    m.points.emplace_back(static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                          static_cast<float>(rng.Normal()));
  }
  const std::vector<std::uint8_t> bytes = SerializeRawCloudMessage(m);
  EXPECT_EQ(bytes.size(), kMessageHeaderBytes + 12u * 1000u);
  EXPECT_EQ(ParseRawCloudMessage(bytes), m);
  EXPECT_EQ(PeekMessageType(bytes), MessageType::kRawCloud);
  // A raw message is not a GMM message and vice versa.
  EXPECT_THROW(ParseMapMessage(bytes), MessageError);
  EXPECT_THROW(ParseRawCloudMessage(SerializeMapMessage(MakeMessage(2, 2))), MessageError);
}

TEST(MapMessageTest, EveryTruncationIsRejected) {
  const std::vector<std::uint8_t> bytes = SerializeMapMessage(MakeMessage(8, 3));
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    const std::span<const std::uint8_t> cut(bytes.data(), len);
    EXPECT_THROW(ParseMapMessage(cut), MessageError) << "length " << len;
    EXPECT_EQ(CodeOf(cut), MessageErrorCode::kTruncated) << "length " << len;
  }
  RawCloudMessage raw;
  raw.points.assign(20, Eigen::Vector3f(1, 2, 3));
  const std::vector<std::uint8_t> raw_bytes = SerializeRawCloudMessage(raw);
  for (std::size_t len = 0; len < raw_bytes.size(); ++len) {
    EXPECT_THROW(ParseRawCloudMessage(std::span(raw_bytes.data(), len)), MessageError);
  }
  // Trailing bytes are rejected too.
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_EQ(CodeOf(longer), MessageErrorCode::kBadSize);
}

TEST(MapMessageTest, RandomByteFlipsAreRejected) {
  const std::vector<std::uint8_t> bytes = SerializeMapMessage(MakeMessage(16, 5));
  Rng rng(99);
  for (int trial = 0; trial < 5000; ++trial) {
    std::vector<std::uint8_t> corrupted = bytes;
    const int flips = 1 + static_cast<int>(rng.UniformIndex(3));
    for (int f = 0; f < flips; ++f) {
      const std::size_t pos = rng.UniformIndex(corrupted.size());
      corrupted[pos] ^= static_cast<std::uint8_t>(1 + rng.UniformIndex(255));
    }
    // 1-3 corrupted bytes are always caught (CRC-32 detects every burst up to 32 bits and
    // structural fields are checked first).
    EXPECT_THROW(ParseMapMessage(corrupted), MessageError) << "trial " << trial;
    // Random garbage of random length never crashes and is rejected.
    std::vector<std::uint8_t> garbage(rng.UniformIndex(800));
    for (auto& b : garbage) b = static_cast<std::uint8_t>(rng.UniformIndex(256));
    if (garbage.size() >= 4) std::memcpy(garbage.data(), "CNPM", 4);
    if (garbage.size() >= 6) {
      garbage[4] = kMessageVersion;
      garbage[5] = 1;
    }
    EXPECT_THROW(ParseMapMessage(garbage), MessageError);
  }
}

TEST(MapMessageTest, StructuralErrorsHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SerializeMapMessage(MakeMessage(4, 6));
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadMagic);
  b = good;
  b[4] = 2;
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadVersion);
  b = good;
  b[5] = 9;
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kWrongType);
  b = good;
  b[60] ^= 0x10;
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadChecksum);
  // Values that pass the CRC but make no sense.
  b = good;
  PutF32(&b, 48 + 4, std::numeric_limits<float>::quiet_NaN());  // mean x of component 0
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadValue);
  b = good;
  PutF32(&b, 48, -0.5f);  // negative weight
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadValue);
  b = good;
  PutF32(&b, 48 + 16, -1.0f);  // covariance xx < 0: not SPD
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadValue);
  b = good;
  PutF32(&b, 28, std::numeric_limits<float>::infinity());  // sensor origin
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadValue);
  // A "negative" (huge) point count.
  b = good;
  for (int i = 0; i < 4; ++i) b[40 + i] = 0xFF;
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kBadSize);
  // A huge component count is caught by the length check before anything is allocated.
  b = good;
  for (int i = 0; i < 4; ++i) b[44 + i] = 0xFF;
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), MessageErrorCode::kTruncated);
}

TEST(MapMessageTest, FromGmmToGmmRoundsToFloat) {
  Gmm gmm;
  Gaussian3 g;
  g.weight = 0.7;
  g.mean = Eigen::Vector3d(1.0 / 3.0, 2.0, -1.0);
  g.covariance << 0.04, 0.01, 0.0, 0.01, 0.09, 0.002, 0.0, 0.002, 0.01;
  Gaussian3 h = g;
  h.weight = 0.3;
  h.mean.x() = 5.0;
  gmm.components = {g, h};
  const MapMessage m = FromGmm(gmm, 4, 9, 1.5, Eigen::Vector3d(0.1, 0.2, 0.3), 120);
  EXPECT_EQ(m.sender, 4u);
  EXPECT_EQ(m.sequence, 9u);
  EXPECT_EQ(m.point_count, 120u);
  const Gmm back = ToGmm(m);
  ASSERT_EQ(back.components.size(), 2u);
  EXPECT_NEAR(back.components[0].weight, 0.7, 1e-7);
  EXPECT_LT((back.components[0].mean - g.mean).norm(), 1e-6);
  EXPECT_LT((back.components[0].covariance - g.covariance).norm(), 1e-8);
  EXPECT_EQ(back.components[0].covariance, back.components[0].covariance.transpose());
  EXPECT_EQ(ParseMapMessage(SerializeMapMessage(m)), m);
}

TEST(MapMessageTest, Crc32KnownValue) {
  const std::string s = "123456789";
  const std::vector<std::uint8_t> bytes(s.begin(), s.end());
  EXPECT_EQ(Crc32(bytes), 0xCBF43926u);
  EXPECT_EQ(Crc32(std::span(bytes).subspan(4), Crc32(std::span(bytes).first(4))), 0xCBF43926u);
}

}  // namespace
}  // namespace canopy::planner::mapping
