#include "planner/active_sensing/dpso_message.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>

#include "common/check.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr std::uint32_t kMagic = 0x42535044;  // "DPSB" little-endian.
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 30;

void PutU8(std::vector<std::uint8_t>* out, std::uint8_t v) { out->push_back(v); }
template <typename T>
void PutLittle(std::vector<std::uint8_t>* out, T value) {
  for (std::size_t b = 0; b < sizeof(T); ++b) {
    out->push_back(static_cast<std::uint8_t>((value >> (8 * b)) & 0xFF));
  }
}
void PutF64(std::vector<std::uint8_t>* out, double v) { PutLittle(out, std::bit_cast<std::uint64_t>(v)); }
void PutF32(std::vector<std::uint8_t>* out, float v) { PutLittle(out, std::bit_cast<std::uint32_t>(v)); }

template <typename T>
T GetLittle(std::span<const std::uint8_t> bytes, std::size_t offset) {
  T value = 0;
  for (std::size_t b = 0; b < sizeof(T); ++b) {
    value |= static_cast<T>(static_cast<T>(bytes[offset + b]) << (8 * b));
  }
  return value;
}

}  // namespace

std::size_t DpsoBestMessageSize(int num_yaws, DpsoYawEncoding encoding) {
  CANOPY_REQUIRE(num_yaws >= 0, "num_yaws must be >= 0, got " << num_yaws);
  const std::size_t per = encoding == DpsoYawEncoding::kFloat32 ? 4 : 8;
  return kHeaderSize + per * static_cast<std::size_t>(num_yaws);
}

std::vector<std::uint8_t> SerializeDpsoBest(const DpsoBestMessage& m, DpsoYawEncoding encoding) {
  CANOPY_REQUIRE(m.sender >= 0 && m.sender <= 65535, "sender must be in [0, 65535], got " << m.sender);
  CANOPY_REQUIRE(m.origin >= 0 && m.origin <= 65535, "origin must be in [0, 65535], got " << m.origin);
  CANOPY_REQUIRE(m.k_index >= 0 && m.k_index <= 65535,
                 "k_index must be in [0, 65535], got " << m.k_index);
  CANOPY_REQUIRE(!m.theta.empty() && m.theta.size() <= 65535,
                 "theta size must be in [1, 65535], got " << m.theta.size());
  CANOPY_REQUIRE(std::isfinite(m.cost), "cost must be finite, got " << m.cost);
  CANOPY_REQUIRE(encoding == DpsoYawEncoding::kFloat64 || encoding == DpsoYawEncoding::kFloat32,
                 "encoding must be kFloat64 or kFloat32, got " << static_cast<int>(encoding));
  for (double y : m.theta) CANOPY_REQUIRE(std::isfinite(y), "theta holds a non-finite yaw " << y);
  std::vector<std::uint8_t> out;
  out.reserve(DpsoBestMessageSize(static_cast<int>(m.theta.size()), encoding));
  PutLittle(&out, kMagic);
  PutU8(&out, kVersion);
  PutU8(&out, static_cast<std::uint8_t>(encoding));
  PutLittle(&out, static_cast<std::uint16_t>(m.sender));
  PutLittle(&out, static_cast<std::uint16_t>(m.origin));
  PutLittle(&out, static_cast<std::uint16_t>(m.k_index));
  PutLittle(&out, static_cast<std::uint16_t>(m.theta.size()));
  PutLittle(&out, m.plan_id);
  PutF64(&out, m.cost);
  for (double y : m.theta) {
    if (encoding == DpsoYawEncoding::kFloat32) {
      PutF32(&out, static_cast<float>(y));
    } else {
      PutF64(&out, y);
    }
  }
  CANOPY_CHECK(out.size() == DpsoBestMessageSize(static_cast<int>(m.theta.size()), encoding));
  return out;
}

DpsoParseResult ParseDpsoBest(std::span<const std::uint8_t> bytes) {
  DpsoParseResult result;
  if (bytes.size() < kHeaderSize) {
    result.status = DpsoParseStatus::kTooShort;
    return result;
  }
  if (GetLittle<std::uint32_t>(bytes, 0) != kMagic) {
    result.status = DpsoParseStatus::kBadMagic;
    return result;
  }
  if (bytes[4] != kVersion) {
    result.status = DpsoParseStatus::kBadVersion;
    return result;
  }
  const std::uint8_t encoding_byte = bytes[5];
  if (encoding_byte > 1) {
    result.status = DpsoParseStatus::kBadEncoding;
    return result;
  }
  const auto encoding = static_cast<DpsoYawEncoding>(encoding_byte);
  DpsoBestMessage& m = result.message;
  m.sender = GetLittle<std::uint16_t>(bytes, 6);
  m.origin = GetLittle<std::uint16_t>(bytes, 8);
  m.k_index = GetLittle<std::uint16_t>(bytes, 10);
  const int num_yaws = GetLittle<std::uint16_t>(bytes, 12);
  m.plan_id = GetLittle<std::uint64_t>(bytes, 14);
  m.cost = std::bit_cast<double>(GetLittle<std::uint64_t>(bytes, 22));
  if (bytes.size() != DpsoBestMessageSize(num_yaws, encoding)) {
    result.status = DpsoParseStatus::kSizeMismatch;
    return result;
  }
  if (num_yaws == 0 || !std::isfinite(m.cost)) {
    result.status = DpsoParseStatus::kBadValue;
    return result;
  }
  m.theta.resize(static_cast<std::size_t>(num_yaws));
  for (int i = 0; i < num_yaws; ++i) {
    double y = 0.0;
    if (encoding == DpsoYawEncoding::kFloat32) {
      y = std::bit_cast<float>(GetLittle<std::uint32_t>(bytes, kHeaderSize + 4 * static_cast<std::size_t>(i)));
    } else {
      y = std::bit_cast<double>(GetLittle<std::uint64_t>(bytes, kHeaderSize + 8 * static_cast<std::size_t>(i)));
    }
    if (!std::isfinite(y) || std::abs(y) > std::numbers::pi + 1e-6) {
      result.status = DpsoParseStatus::kBadValue;
      return result;
    }
    m.theta[static_cast<std::size_t>(i)] = y;
  }
  result.status = DpsoParseStatus::kOk;
  return result;
}

}  // namespace canopy::planner::active_sensing
