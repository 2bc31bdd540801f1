#include "planner/mapping/map_message.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "common/check.h"

namespace canopy::planner::mapping {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'C', 'N', 'P', 'M'};
constexpr std::size_t kCrcOffset = 8;

constexpr std::array<std::uint32_t, 256> MakeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = MakeCrcTable();

constexpr const char* kParseMap = "ParseMapMessage";
constexpr const char* kParseRaw = "ParseRawCloudMessage";
constexpr const char* kPeek = "PeekMessageType";

/// CRC-32 of a message: every byte except the CRC field itself.
std::uint32_t MessageCrc(std::span<const std::uint8_t> bytes) {
  const std::uint32_t crc = Crc32(bytes.first(kCrcOffset));
  return Crc32(bytes.subspan(kCrcOffset + 4), crc);
}

/// The bytes written, with the CRC field filled in.
std::vector<std::uint8_t> Finish(wire::Writer* w) {
  w->PatchU32(kCrcOffset, MessageCrc(w->bytes()));
  return w->Finish();
}

struct Header {
  MessageType type = MessageType::kGmm;
  std::uint32_t sender = 0;
  std::uint32_t sequence = 0;
  double time = 0.0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  std::uint32_t point_count = 0;
  std::uint32_t item_count = 0;
};

void WriteHeader(const Header& h, wire::Writer* w) {
  CANOPY_REQUIRE(std::isfinite(h.time), "time is not finite: " << h.time);
  CANOPY_REQUIRE(h.origin.allFinite(), "sensor_origin is not finite");
  CANOPY_REQUIRE(h.point_count <= kMaxMessagePoints, "point_count too large: " << h.point_count);
  w->Bytes(kMagic);
  w->U8(kMessageVersion);
  w->U8(static_cast<std::uint8_t>(h.type));
  w->U16(0);
  w->U32(0);  // CRC, filled in by Finish
  w->U32(h.sender);
  w->U32(h.sequence);
  w->F64(h.time);
  for (int i = 0; i < 3; ++i) w->F32(h.origin[i]);
  w->U32(h.point_count);
  w->U32(h.item_count);
}

/// Reads the prefix (magic, version) and type byte of a buffer at least a header long.
wire::Parsed<std::uint8_t> ReadType(std::span<const std::uint8_t> bytes, const char* parser,
                                    wire::Reader* r) {
  if (auto error = wire::ReadPrefix(r, kMagic, kMessageVersion, parser)) return *std::move(error);
  if (bytes.size() < kMessageHeaderBytes) {
    return wire::MakeError(parser, wire::ErrorCode::kTruncated,
                           std::to_string(bytes.size()) + " bytes, shorter than the header");
  }
  return r->U8();
}

/// Validates everything the header can say about the buffer and reads it; `r` is left after
/// the header.
wire::Parsed<Header> ReadHeader(std::span<const std::uint8_t> bytes, MessageType expected,
                                std::size_t item_bytes, const char* parser, wire::Reader* r) {
  const wire::Parsed<std::uint8_t> type = ReadType(bytes, parser, r);
  if (!type) return type.error();
  if (*type != static_cast<std::uint8_t>(expected)) {
    return wire::MakeError(parser, wire::ErrorCode::kWrongType,
                           "type " + std::to_string(*type) + ", expected " +
                               std::to_string(static_cast<int>(expected)));
  }
  const std::uint16_t reserved = r->U16();
  const std::uint32_t stored_crc = r->U32();
  Header h;
  h.type = expected;
  h.sender = r->U32();
  h.sequence = r->U32();
  h.time = r->F64();
  for (int i = 0; i < 3; ++i) h.origin[i] = r->F32();
  h.point_count = r->U32();
  h.item_count = r->U32();
  CANOPY_CHECK(r->ok() && r->offset() == kMessageHeaderBytes);
  // Size before checksum, so that a truncated message reports as truncated.
  const std::uint64_t expected_size =
      kMessageHeaderBytes + static_cast<std::uint64_t>(h.item_count) * item_bytes;
  if (bytes.size() != expected_size) {
    return wire::MakeError(
        parser,
        bytes.size() < expected_size ? wire::ErrorCode::kTruncated : wire::ErrorCode::kBadSize,
        std::to_string(bytes.size()) + " bytes, the header declares " +
            std::to_string(expected_size));
  }
  if (MessageCrc(bytes) != stored_crc) {
    return wire::MakeError(parser, wire::ErrorCode::kBadChecksum, "CRC-32 mismatch");
  }
  if (reserved != 0) {
    return wire::MakeError(parser, wire::ErrorCode::kBadValue, "reserved field is not 0");
  }
  if (!std::isfinite(h.time)) {
    return wire::MakeError(parser, wire::ErrorCode::kBadValue, "time is not finite");
  }
  if (!h.origin.allFinite()) {
    return wire::MakeError(parser, wire::ErrorCode::kBadValue, "sensor origin is not finite");
  }
  if (h.point_count > kMaxMessagePoints) {
    return wire::MakeError(parser, wire::ErrorCode::kBadSize,
                           "point count " + std::to_string(h.point_count) + " exceeds " +
                               std::to_string(kMaxMessagePoints));
  }
  return h;
}

Eigen::Matrix3d CovarianceOf(const GmmComponentF& c) {
  const auto& v = c.covariance;
  Eigen::Matrix3d s;
  s << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
  return s;
}

}  // namespace

std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  std::uint32_t c = ~crc;
  for (std::uint8_t b : bytes) c = kCrcTable[(c ^ b) & 0xFFu] ^ (c >> 8);
  return ~c;
}

std::vector<std::uint8_t> SerializeMapMessage(const MapMessage& message) {
  CANOPY_REQUIRE(message.components.size() <= kMaxMessagePoints,
                 "too many components: " << message.components.size());
  CANOPY_REQUIRE(message.components.size() <= std::max<std::uint32_t>(message.point_count, 1),
                 "more components (" << message.components.size() << ") than points ("
                                     << message.point_count << ")");
  Header h;
  h.type = MessageType::kGmm;
  h.sender = message.sender;
  h.sequence = message.sequence;
  h.time = message.time;
  h.origin = message.sensor_origin;
  h.point_count = message.point_count;
  h.item_count = static_cast<std::uint32_t>(message.components.size());
  wire::Writer w(kMessageHeaderBytes + kGmmComponentBytes * message.components.size());
  WriteHeader(h, &w);
  for (const GmmComponentF& c : message.components) {
    CANOPY_REQUIRE(std::isfinite(c.weight) && c.weight >= 0.0f && c.mean.allFinite(),
                   "component with a bad weight or mean");
    w.F32(c.weight);
    for (int i = 0; i < 3; ++i) w.F32(c.mean[i]);
    for (float v : c.covariance) {
      CANOPY_REQUIRE(std::isfinite(v), "component covariance is not finite");
      w.F32(v);
    }
  }
  return Finish(&w);
}

wire::Parsed<MapMessage> ParseMapMessage(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  const wire::Parsed<Header> h =
      ReadHeader(bytes, MessageType::kGmm, kGmmComponentBytes, kParseMap, &r);
  if (!h) return h.error();
  if (h->item_count > std::max<std::uint32_t>(h->point_count, 1)) {
    return wire::MakeError(kParseMap, wire::ErrorCode::kBadSize, "more components than points");
  }
  MapMessage m;
  m.sender = h->sender;
  m.sequence = h->sequence;
  m.time = h->time;
  m.sensor_origin = h->origin;
  m.point_count = h->point_count;
  m.components.resize(h->item_count);
  for (std::uint32_t k = 0; k < h->item_count; ++k) {
    GmmComponentF& c = m.components[k];
    c.weight = r.F32();
    for (int i = 0; i < 3; ++i) c.mean[i] = r.F32();
    for (float& v : c.covariance) v = r.F32();
    bool finite = std::isfinite(c.weight) && c.mean.allFinite();
    for (float v : c.covariance) finite = finite && std::isfinite(v);
    if (!finite) {
      return wire::MakeError(kParseMap, wire::ErrorCode::kBadValue,
                             "component " + std::to_string(k) + " not finite");
    }
    if (c.weight < 0.0f || c.weight > 1.0001f) {
      return wire::MakeError(kParseMap, wire::ErrorCode::kBadValue,
                             "component " + std::to_string(k) + " weight out of [0, 1]");
    }
    Eigen::LLT<Eigen::Matrix3d> llt(CovarianceOf(c));
    if (llt.info() != Eigen::Success) {
      return wire::MakeError(kParseMap, wire::ErrorCode::kBadValue,
                             "component " + std::to_string(k) + " covariance not SPD");
    }
  }
  CANOPY_CHECK(r.ok() && r.AtEnd());
  return m;
}

std::vector<std::uint8_t> SerializeRawCloudMessage(const RawCloudMessage& message) {
  CANOPY_REQUIRE(message.points.size() <= kMaxMessagePoints,
                 "too many points: " << message.points.size());
  Header h;
  h.type = MessageType::kRawCloud;
  h.sender = message.sender;
  h.sequence = message.sequence;
  h.time = message.time;
  h.origin = message.sensor_origin;
  h.point_count = static_cast<std::uint32_t>(message.points.size());
  h.item_count = h.point_count;
  wire::Writer w(kMessageHeaderBytes + kRawPointBytes * message.points.size());
  WriteHeader(h, &w);
  for (const Eigen::Vector3f& p : message.points) {
    CANOPY_REQUIRE(p.allFinite(), "point is not finite");
    for (int i = 0; i < 3; ++i) w.F32(p[i]);
  }
  return Finish(&w);
}

wire::Parsed<RawCloudMessage> ParseRawCloudMessage(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  const wire::Parsed<Header> h =
      ReadHeader(bytes, MessageType::kRawCloud, kRawPointBytes, kParseRaw, &r);
  if (!h) return h.error();
  if (h->item_count != h->point_count) {
    return wire::MakeError(kParseRaw, wire::ErrorCode::kBadSize,
                           "point count and item count differ");
  }
  RawCloudMessage m;
  m.sender = h->sender;
  m.sequence = h->sequence;
  m.time = h->time;
  m.sensor_origin = h->origin;
  m.points.resize(h->item_count);
  for (Eigen::Vector3f& p : m.points) {
    for (int i = 0; i < 3; ++i) p[i] = r.F32();
    if (!p.allFinite()) {
      return wire::MakeError(kParseRaw, wire::ErrorCode::kBadValue, "point not finite");
    }
  }
  CANOPY_CHECK(r.ok() && r.AtEnd());
  return m;
}

wire::Parsed<MessageType> PeekMessageType(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  const wire::Parsed<std::uint8_t> type = ReadType(bytes, kPeek, &r);
  if (!type) return type.error();
  if (*type != static_cast<std::uint8_t>(MessageType::kGmm) &&
      *type != static_cast<std::uint8_t>(MessageType::kRawCloud)) {
    return wire::MakeError(kPeek, wire::ErrorCode::kWrongType,
                           "unknown type " + std::to_string(*type));
  }
  return static_cast<MessageType>(*type);
}

MapMessage FromGmm(const Gmm& gmm, std::uint32_t sender, std::uint32_t sequence, double time,
                   const Eigen::Vector3d& sensor_origin_W, std::uint32_t point_count) {
  MapMessage m;
  m.sender = sender;
  m.sequence = sequence;
  m.time = time;
  m.sensor_origin = sensor_origin_W.cast<float>();
  m.point_count = point_count;
  m.components.reserve(gmm.components.size());
  for (const Gaussian3& g : gmm.components) {
    GmmComponentF c;
    c.weight = static_cast<float>(g.weight);
    c.mean = g.mean.cast<float>();
    const Eigen::Matrix3d& s = g.covariance;
    c.covariance = {static_cast<float>(s(0, 0)), static_cast<float>(s(0, 1)),
                    static_cast<float>(s(0, 2)), static_cast<float>(s(1, 1)),
                    static_cast<float>(s(1, 2)), static_cast<float>(s(2, 2))};
    m.components.push_back(c);
  }
  return m;
}

Gmm ToGmm(const MapMessage& message) {
  Gmm gmm;
  gmm.components.reserve(message.components.size());
  for (const GmmComponentF& c : message.components) {
    Gaussian3 g;
    g.weight = c.weight;
    g.mean = c.mean.cast<double>();
    g.covariance = CovarianceOf(c);
    gmm.components.push_back(g);
  }
  return gmm;
}

}  // namespace canopy::planner::mapping
