#include "planner/mapping/map_message.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "common/random.h"
#include "tests/planner/wire_properties.h"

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

wire::ErrorCode CodeOf(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<MapMessage> m = ParseMapMessage(bytes);
  if (m.ok()) {
    ADD_FAILURE() << "accepted";
    return wire::ErrorCode::kBadValue;
  }
  EXPECT_EQ(m.error().message.rfind("ParseMapMessage: ", 0), 0u) << m.error().message;
  return m.error().code;
}

wire_testing::RoundTrip MapRoundTrip() {
  return wire_testing::MakeRoundTrip(ParseMapMessage, SerializeMapMessage);
}

wire_testing::RoundTrip RawRoundTrip() {
  return wire_testing::MakeRoundTrip(ParseRawCloudMessage, SerializeRawCloudMessage);
}

RawCloudMessage MakeRaw(int num_points) {
  RawCloudMessage raw;
  raw.sender = 5;
  raw.sequence = 6;
  raw.time = 7.5;
  raw.sensor_origin = Eigen::Vector3f(0.5f, -1.0f, 1.5f);
  for (int i = 0; i < num_points; ++i) raw.points.emplace_back(0.25f * i, 2.0f, -0.5f * i);
  return raw;
}

TEST(MapMessageTest, RoundTripsExactlyWithHeaderPlus40BytesPerComponent) {
  for (int k : {0, 1, 5, 16, 32}) {
    const MapMessage m = MakeMessage(k, 10 + k);
    const std::vector<std::uint8_t> bytes = SerializeMapMessage(m);
    EXPECT_EQ(bytes.size(), kMessageHeaderBytes + 40u * k);
    EXPECT_EQ(kMessageHeaderBytes, 48u);
    const wire::Parsed<MapMessage> back = ParseMapMessage(bytes);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(*back, m);
    EXPECT_EQ(SerializeMapMessage(*back), bytes);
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
  const wire::Parsed<RawCloudMessage> back = ParseRawCloudMessage(bytes);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(*back, m);
  EXPECT_EQ(*PeekMessageType(bytes), MessageType::kRawCloud);
  EXPECT_EQ(*PeekMessageType(SerializeMapMessage(MakeMessage(2, 2))), MessageType::kGmm);
  // A raw message is not a GMM message and vice versa.
  EXPECT_EQ(CodeOf(bytes), wire::ErrorCode::kWrongType);
  EXPECT_EQ(ParseRawCloudMessage(SerializeMapMessage(MakeMessage(2, 2))).error().code,
            wire::ErrorCode::kWrongType);
}

TEST(MapMessageTest, EveryTruncationIsRejected) {
  wire_testing::ExpectEveryTruncationRejected(MapRoundTrip(),
                                              SerializeMapMessage(MakeMessage(8, 3)));
  wire_testing::ExpectEveryTruncationRejected(MapRoundTrip(),
                                              SerializeMapMessage(MakeMessage(0, 3)));
  wire_testing::ExpectEveryTruncationRejected(RawRoundTrip(),
                                              SerializeRawCloudMessage(MakeRaw(20)));
  // Trailing bytes are rejected too.
  std::vector<std::uint8_t> longer = SerializeMapMessage(MakeMessage(8, 3));
  longer.push_back(0);
  EXPECT_EQ(CodeOf(longer), wire::ErrorCode::kBadSize);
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
    EXPECT_FALSE(ParseMapMessage(corrupted).ok()) << "trial " << trial;
  }
}

TEST(MapMessageTest, RandomBytesAreRejectedOrParseExactly) {
  const std::vector<std::uint8_t> gmm = SerializeMapMessage(MakeMessage(2, 7));
  const std::vector<std::uint8_t> raw = SerializeRawCloudMessage(MakeRaw(3));
  // Magic, version and type kept: the CRC rejects them all.
  for (const auto& [round_trip, valid] :
       {std::pair(MapRoundTrip(), gmm), std::pair(RawRoundTrip(), raw)}) {
    const wire_testing::Tally tally = wire_testing::ExpectRandomBytesRejectedOrExact(
        round_trip, valid, /*keep=*/6, {0, 4, 6, 47, 48, valid.size() - 1, valid.size(), 800},
        /*max_length=*/800, /*seed=*/41, /*num_trials=*/4500);
    EXPECT_EQ(tally.accepted, 0);
  }
  // The whole header kept and the CRC recomputed: what is left for the parser is the payload
  // values (and the header's own, for counts that agree with the length).
  Rng rng(42);
  wire_testing::Tally gmm_tally, raw_tally;
  for (int trial = 0; trial < 3000; ++trial) {
    const bool is_gmm = trial % 2 == 0;
    std::vector<std::uint8_t> b = is_gmm ? gmm : raw;
    const std::size_t from = trial % 3 == 0 ? 12 : kMessageHeaderBytes;  // header fields too
    for (std::size_t i = from; i < b.size(); ++i) {
      b[i] = static_cast<std::uint8_t>(rng.NextU64());
    }
    if (from == 12) {
      for (std::size_t i = 40; i < 48; ++i) b[i] = (is_gmm ? gmm : raw)[i];  // the counts
    }
    FixCrc(&b);
    wire_testing::CheckOne(is_gmm ? MapRoundTrip() : RawRoundTrip(), b,
                           is_gmm ? &gmm_tally : &raw_tally);
  }
  EXPECT_GT(raw_tally.accepted, 100);  // random float32 points are mostly finite
  EXPECT_GT(gmm_tally.rejected, 100);  // random covariances are mostly not SPD
}

TEST(MapMessageTest, SingleByteCorruptionsAreRejected) {
  for (const auto& [round_trip, good] :
       {std::pair(MapRoundTrip(), SerializeMapMessage(MakeMessage(4, 8))),
        std::pair(RawRoundTrip(), SerializeRawCloudMessage(MakeRaw(10)))}) {
    const wire_testing::Tally tally =
        wire_testing::ExpectSingleByteCorruptionsRejectedOrExact(round_trip, good);
    EXPECT_EQ(tally.accepted, 0);  // the CRC catches every one
    EXPECT_EQ(tally.rejected, static_cast<int>(good.size()) * 255);
  }
}

// PeekMessageType reads the first 6 bytes of a buffer at least a header long: accepted exactly
// when those say magic, version and a known type.
bool PeekOracle(std::span<const std::uint8_t> b) {
  return b.size() >= kMessageHeaderBytes && b[0] == 'C' && b[1] == 'N' && b[2] == 'P' &&
         b[3] == 'M' && b[4] == kMessageVersion && (b[5] == 1 || b[5] == 2);
}

void ExpectPeekIsExact(const std::vector<std::uint8_t>& b) {
  const wire::Parsed<MessageType> type = PeekMessageType(b);
  ASSERT_EQ(type.ok(), PeekOracle(b)) << b.size() << " bytes";
  if (type.ok()) {
    EXPECT_EQ(static_cast<std::uint8_t>(*type), b[5]);
  } else {
    EXPECT_EQ(type.error().message.rfind("PeekMessageType: ", 0), 0u) << type.error().message;
  }
}

TEST(MapMessageTest, PeekRejectsEveryTruncationShorterThanTheHeader) {
  for (const std::vector<std::uint8_t>& good :
       {SerializeMapMessage(MakeMessage(3, 9)), SerializeRawCloudMessage(MakeRaw(4))}) {
    for (std::size_t len = 0; len < good.size(); ++len) {
      const std::vector<std::uint8_t> cut(good.begin(),
                                          good.begin() + static_cast<std::ptrdiff_t>(len));
      const wire::Parsed<MessageType> type = PeekMessageType(cut);
      if (len < kMessageHeaderBytes) {
        ASSERT_FALSE(type.ok()) << len;
        EXPECT_EQ(type.error().code, wire::ErrorCode::kTruncated) << len;
      } else {
        // Peek does not validate the rest; the parse of the type it names rejects the cut.
        ASSERT_TRUE(type.ok()) << len;
        if (*type == MessageType::kGmm) {
          EXPECT_EQ(ParseMapMessage(cut).error().code, wire::ErrorCode::kTruncated) << len;
        } else {
          EXPECT_EQ(ParseRawCloudMessage(cut).error().code, wire::ErrorCode::kTruncated) << len;
        }
      }
    }
  }
}

TEST(MapMessageTest, PeekOfRandomBytesIsExact) {
  const std::vector<std::uint8_t> good = SerializeMapMessage(MakeMessage(1, 9));
  Rng rng(43);
  for (int trial = 0; trial < 6000; ++trial) {
    std::vector<std::uint8_t> b(trial % 2 == 0 ? rng.UniformIndex(100) : good.size());
    for (std::uint8_t& v : b) v = static_cast<std::uint8_t>(rng.NextU64());
    // Most keep the magic; some the version; some a type byte of 0..3.
    const std::size_t keep = std::min<std::size_t>(b.size(), trial % 3 == 0 ? 0 : 4 + trial % 2);
    std::copy_n(good.begin(), keep, b.begin());
    if (b.size() > 5 && trial % 5 != 0) b[5] = static_cast<std::uint8_t>(rng.UniformIndex(4));
    ExpectPeekIsExact(b);
  }
}

TEST(MapMessageTest, PeekOfSingleByteCorruptionsIsExact) {
  const std::vector<std::uint8_t> good = SerializeRawCloudMessage(MakeRaw(2));
  std::vector<std::uint8_t> b = good;
  for (std::size_t at = 0; at < good.size(); ++at) {
    for (int delta = 1; delta < 256; ++delta) {
      b[at] = static_cast<std::uint8_t>(good[at] ^ delta);
      ExpectPeekIsExact(b);
    }
    b[at] = good[at];
  }
}

TEST(MapMessageTest, StructuralErrorsHaveTheirCodes) {
  const std::vector<std::uint8_t> good = SerializeMapMessage(MakeMessage(4, 6));
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadMagic);
  b = good;
  b[4] = 2;
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadVersion);
  b = good;
  b[5] = 9;
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kWrongType);
  b = good;
  b[60] ^= 0x10;
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadChecksum);
  // Values that pass the CRC but make no sense.
  b = good;
  PutF32(&b, 48 + 4, std::numeric_limits<float>::quiet_NaN());  // mean x of component 0
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  b = good;
  PutF32(&b, 48, -0.5f);  // negative weight
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  b = good;
  PutF32(&b, 48 + 16, -1.0f);  // covariance xx < 0: not SPD
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  b = good;
  PutF32(&b, 28, std::numeric_limits<float>::infinity());  // sensor origin
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  // A "negative" (huge) point count.
  b = good;
  for (int i = 0; i < 4; ++i) b[40 + i] = 0xFF;
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadSize);
  // A huge component count is caught by the length check before anything is allocated.
  b = good;
  for (int i = 0; i < 4; ++i) b[44 + i] = 0xFF;
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kTruncated);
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
  EXPECT_EQ(*ParseMapMessage(SerializeMapMessage(m)), m);
}

TEST(MapMessageTest, Crc32KnownValue) {
  const std::string s = "123456789";
  const std::vector<std::uint8_t> bytes(s.begin(), s.end());
  EXPECT_EQ(Crc32(bytes), 0xCBF43926u);
  EXPECT_EQ(Crc32(std::span(bytes).subspan(4), Crc32(std::span(bytes).first(4))), 0xCBF43926u);
}

}  // namespace
}  // namespace canopy::planner::mapping
