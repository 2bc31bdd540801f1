#include "planner/mapping/map_message.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "common/random.h"
#include "tests/planner/wire_properties.h"

namespace canopy::planner::mapping {
namespace {

// A random SPD covariance: principal standard deviations in [sigma_lo, sigma_hi] m, axes at a
// random rotation.
Eigen::Matrix3d RotatedCovariance(Rng* rng, const Eigen::Vector3d& sigma) {
  Eigen::Quaterniond q(rng->Normal(), rng->Normal(), rng->Normal(), rng->Normal());
  q.normalize();
  const Eigen::Matrix3d r = q.toRotationMatrix();
  return r * sigma.cwiseAbs2().asDiagonal() * r.transpose();
}

Eigen::Matrix3d RandomCovariance(Rng* rng, double sigma_lo, double sigma_hi) {
  return RotatedCovariance(
      rng, Eigen::Vector3d(rng->Uniform(sigma_lo, sigma_hi), rng->Uniform(sigma_lo, sigma_hi),
                           rng->Uniform(sigma_lo, sigma_hi)));
}

Gmm RandomGmm(int num_components, Rng* rng, const Eigen::Vector3d& around, double reach) {
  Gmm gmm;
  for (int k = 0; k < num_components; ++k) {
    Gaussian3 g;
    g.weight = 1.0 / num_components;
    g.mean = around + Eigen::Vector3d(rng->Uniform(-reach, reach), rng->Uniform(-reach, reach),
                                      rng->Uniform(-reach, reach));
    g.covariance = RandomCovariance(rng, 0.005, 0.5);
    gmm.components.push_back(g);
  }
  return gmm;
}

MapMessage MakeMessage(int num_components, std::uint64_t seed) {
  Rng rng(seed);
  const Eigen::Vector3d origin(-4.5, 1.25, 1.0);
  MapMessage m = FromGmm(RandomGmm(num_components, &rng, origin, 6.0), 3, 77, 12.345678901234,
                         origin, 50u * static_cast<std::uint32_t>(num_components));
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

TEST(MapMessageTest, RoundTripsExactlyWithHeaderPlus14BytesPerComponent) {
  for (int k : {0, 1, 5, 16, 32}) {
    const MapMessage m = MakeMessage(k, 10 + k);
    const std::vector<std::uint8_t> bytes = SerializeMapMessage(m);
    EXPECT_EQ(bytes.size(), kMessageHeaderBytes + 14u * k);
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
  EXPECT_EQ(b[6], m.mean_exponent);
  EXPECT_EQ(b[48] | (b[49] << 8), m.components[0].weight);
  EXPECT_EQ(static_cast<std::int16_t>(b[50] | (b[51] << 8)), m.components[0].mean[0]);
  EXPECT_EQ(b[56], m.components[0].log_sigma[0]);
  EXPECT_EQ(static_cast<std::int8_t>(b[59]), m.components[0].rotation[0]);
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
  b[4] = 1;  // the float32 format of version 1
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadVersion);
  b = good;
  b[5] = 9;
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kWrongType);
  b = good;
  b[60] ^= 0x10;
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadChecksum);
  // Values that pass the CRC but make no sense.
  b = good;
  for (int i = 0; i < 3; ++i) b[48 + 11 + i] = 100;  // rotation code outside the unit ball
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  b = good;
  b[6] = kMaxMeanExponent + 1;
  FixCrc(&b);
  EXPECT_EQ(CodeOf(b), wire::ErrorCode::kBadValue);
  b = good;
  b[7] = 1;  // reserved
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

// 2-Wasserstein distance between N(0, a) and N(0, b): the RMS displacement of samples of one
// moved onto the other, m.
double Wasserstein2(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d ra = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(a).operatorSqrt();
  const Eigen::Matrix3d m = ra * b * ra;
  const Eigen::Matrix3d cross =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(0.5 * (m + m.transpose())).operatorSqrt();
  return std::sqrt(std::max(0.0, (a + b - 2.0 * cross).trace()));
}

// The quantisation's error bounds, over random mixtures with round, flat and needle-like
// components at random orientations: means to half a unit of 2^-e m, weights to 1/131070, and
// each covariance to a 2-Wasserstein distance (the RMS displacement of its samples) under 3 %
// of its largest standard deviation: its axes to about a degree, its deviations to 1.9 %.
TEST(MapMessageTest, QuantisationKeepsTheMixtureWithinItsBounds) {
  Rng rng(17);
  double worst_metric = 0.0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d origin(rng.Uniform(-30, 30), rng.Uniform(-30, 30), rng.Uniform(0, 3));
    const double reach = trial % 4 == 0 ? 40.0 : 5.0;
    Gmm gmm = RandomGmm(8, &rng, origin, reach);
    for (std::size_t k = 0; k < gmm.components.size(); ++k) {
      if (k % 3 == 1) {  // flat: a patch of a trunk's surface
        gmm.components[k].covariance = RotatedCovariance(&rng, Eigen::Vector3d(0.3, 0.2, 0.004));
      } else if (k % 3 == 2) {  // a needle
        gmm.components[k].covariance = RotatedCovariance(&rng, Eigen::Vector3d(0.5, 0.005, 0.004));
      }
    }
    const MapMessage m = FromGmm(gmm, 1, 2, 3.0, origin, 400);
    EXPECT_EQ(*ParseMapMessage(SerializeMapMessage(m)), m);
    const double unit = std::ldexp(1.0, -m.mean_exponent);
    double farthest = 0.0;
    for (const Gaussian3& g : gmm.components) {
      farthest = std::max(farthest, (g.mean - origin).cwiseAbs().maxCoeff());
    }
    EXPECT_GE(unit * 32767.0, farthest);
    if (m.mean_exponent < kMaxMeanExponent) {
      EXPECT_LT(unit * 32767.0, 2.0 * farthest + 0.1);
    }
    const Gmm back = ToGmm(m);
    ASSERT_EQ(back.components.size(), gmm.components.size());
    for (std::size_t k = 0; k < gmm.components.size(); ++k) {
      const Gaussian3& a = gmm.components[k];
      const Gaussian3& b = back.components[k];
      EXPECT_NEAR(b.weight, a.weight, 0.5 / 65535.0 + 1e-12);
      // The float32 sensor origin plus half a unit.
      EXPECT_LT((b.mean - a.mean).cwiseAbs().maxCoeff(), 0.5 * unit + 1e-5 * origin.norm() + 1e-9);
      EXPECT_EQ(b.covariance, b.covariance.transpose());
      const double sigma_max =
          std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(a.covariance).eigenvalues()(2));
      worst_metric = std::max(worst_metric, Wasserstein2(a.covariance, b.covariance) / sigma_max);
    }
  }
  EXPECT_LT(worst_metric, 0.03);
  EXPECT_GT(worst_metric, 1e-4);  // it is lossy: the bound is what is tested
}

TEST(MapMessageTest, FromGmmRefusesWhatItCannotCarry) {
  Gmm gmm;
  Gaussian3 g;
  g.mean = Eigen::Vector3d(1e5, 0, 0);  // 2^15 m is the farthest a mean can be
  g.covariance = 0.01 * Eigen::Matrix3d::Identity();
  gmm.components = {g};
  EXPECT_THROW(FromGmm(gmm, 0, 0, 0.0, Eigen::Vector3d::Zero(), 10), std::invalid_argument);
  gmm.components[0].mean = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_THROW(FromGmm(gmm, 0, 0, 0.0, Eigen::Vector3d::Zero(), 10), std::invalid_argument);
}

TEST(MapMessageTest, Crc32KnownValue) {
  const std::string s = "123456789";
  const std::vector<std::uint8_t> bytes(s.begin(), s.end());
  EXPECT_EQ(Crc32(bytes), 0xCBF43926u);
  EXPECT_EQ(Crc32(std::span(bytes).subspan(4), Crc32(std::span(bytes).first(4))), 0xCBF43926u);
}

}  // namespace
}  // namespace canopy::planner::mapping
