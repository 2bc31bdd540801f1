#include "planner/active_sensing/dpso_message.h"

#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "common/check.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'D', 'P', 'S', 'B'};  // u32 0x42535044, LE
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 30;
constexpr const char* kParser = "ParseDpsoBest";

}  // namespace

std::size_t DpsoBestMessageSize(int num_yaws, DpsoYawEncoding encoding) {
  CANOPY_REQUIRE(num_yaws >= 0, "num_yaws must be >= 0, got " << num_yaws);
  const std::size_t per = encoding == DpsoYawEncoding::kFloat32 ? 4 : 8;
  return kHeaderSize + per * static_cast<std::size_t>(num_yaws);
}

std::vector<std::uint8_t> SerializeDpsoBest(const DpsoBestMessage& m, DpsoYawEncoding encoding) {
  CANOPY_REQUIRE(m.sender >= 0 && m.sender <= 65535,
                 "sender must be in [0, 65535], got " << m.sender);
  CANOPY_REQUIRE(m.origin >= 0 && m.origin <= 65535,
                 "origin must be in [0, 65535], got " << m.origin);
  CANOPY_REQUIRE(m.k_index >= 0 && m.k_index <= 65535,
                 "k_index must be in [0, 65535], got " << m.k_index);
  CANOPY_REQUIRE(!m.theta.empty() && m.theta.size() <= 65535,
                 "theta size must be in [1, 65535], got " << m.theta.size());
  CANOPY_REQUIRE(std::isfinite(m.cost), "cost must be finite, got " << m.cost);
  CANOPY_REQUIRE(encoding == DpsoYawEncoding::kFloat64 || encoding == DpsoYawEncoding::kFloat32,
                 "encoding must be kFloat64 or kFloat32, got " << static_cast<int>(encoding));
  for (double y : m.theta) CANOPY_REQUIRE(std::isfinite(y), "theta holds a non-finite yaw " << y);
  const std::size_t size = DpsoBestMessageSize(static_cast<int>(m.theta.size()), encoding);
  wire::Writer w(size);
  w.Bytes(kMagic);
  w.U8(kVersion);
  w.U8(static_cast<std::uint8_t>(encoding));
  w.U16(static_cast<std::uint16_t>(m.sender));
  w.U16(static_cast<std::uint16_t>(m.origin));
  w.U16(static_cast<std::uint16_t>(m.k_index));
  w.U16(static_cast<std::uint16_t>(m.theta.size()));
  w.U64(m.plan_id);
  w.F64(m.cost);
  for (double y : m.theta) {
    if (encoding == DpsoYawEncoding::kFloat32) {
      w.F32(static_cast<float>(y));
    } else {
      w.F64(y);
    }
  }
  CANOPY_CHECK(w.size() == size);
  return w.Finish();
}

wire::Parsed<DpsoBestMessage> ParseDpsoBest(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  if (auto error = wire::ReadPrefix(&r, kMagic, kVersion, kParser)) return *std::move(error);
  const std::uint8_t encoding_byte = r.U8();
  DpsoBestMessage m;
  m.sender = r.U16();
  m.origin = r.U16();
  m.k_index = r.U16();
  const int num_yaws = r.U16();
  m.plan_id = r.U64();
  m.cost = r.F64();
  if (!r.ok()) {
    return wire::MakeError(kParser, wire::ErrorCode::kTruncated,
                           std::to_string(bytes.size()) + " bytes, shorter than the header");
  }
  if (encoding_byte > 1) {
    return wire::MakeError(kParser, wire::ErrorCode::kBadValue,
                           "unknown yaw encoding " + std::to_string(encoding_byte));
  }
  const auto encoding = static_cast<DpsoYawEncoding>(encoding_byte);
  const std::size_t size = DpsoBestMessageSize(num_yaws, encoding);
  if (bytes.size() != size) {
    return wire::MakeError(
        kParser, bytes.size() < size ? wire::ErrorCode::kTruncated : wire::ErrorCode::kBadSize,
        std::to_string(bytes.size()) + " bytes, the header announces " + std::to_string(size));
  }
  if (num_yaws == 0) return wire::MakeError(kParser, wire::ErrorCode::kBadValue, "no yaws");
  if (!std::isfinite(m.cost)) return wire::MakeError(kParser, wire::ErrorCode::kBadValue, "cost");
  m.theta.resize(static_cast<std::size_t>(num_yaws));
  for (double& y : m.theta) {
    y = encoding == DpsoYawEncoding::kFloat32 ? static_cast<double>(r.F32()) : r.F64();
    if (!std::isfinite(y) || std::abs(y) > std::numbers::pi + 1e-6) {
      return wire::MakeError(kParser, wire::ErrorCode::kBadValue, "yaw " + std::to_string(y));
    }
  }
  CANOPY_CHECK(r.ok() && r.AtEnd());
  return m;
}

}  // namespace canopy::planner::active_sensing
