#include "planner/mapping/map_message.h"

#include <Eigen/Cholesky>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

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

/// Appends little-endian values.
class Writer {
 public:
  explicit Writer(std::size_t size) { bytes_.reserve(size); }
  void U8(std::uint8_t v) { bytes_.push_back(v); }
  void U16(std::uint16_t v) { Uint(v, 2); }
  void U32(std::uint32_t v) { Uint(v, 4); }
  void F32(float v) { U32(std::bit_cast<std::uint32_t>(v)); }
  void F64(double v) { Uint(std::bit_cast<std::uint64_t>(v), 8); }
  std::vector<std::uint8_t> Finish() {
    std::uint32_t crc = Crc32(std::span(bytes_).first(kCrcOffset));
    crc = Crc32(std::span(bytes_).subspan(kCrcOffset + 4), crc);
    for (int i = 0; i < 4; ++i) bytes_[kCrcOffset + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    return std::move(bytes_);
  }

 private:
  void Uint(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t> bytes_;
};

/// Reads little-endian values with a bounds check on every read.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint8_t U8() { return static_cast<std::uint8_t>(Uint(1)); }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Uint(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Uint(4)); }
  float F32() { return std::bit_cast<float>(U32()); }
  double F64() { return std::bit_cast<double>(Uint(8)); }

 private:
  std::uint64_t Uint(int n) {
    if (pos_ + static_cast<std::size_t>(n) > bytes_.size()) {
      throw MessageError(MessageErrorCode::kTruncated, "map message: read past the end");
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(bytes_[pos_ + i]) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

struct Header {
  MessageType type = MessageType::kGmm;
  std::uint32_t sender = 0;
  std::uint32_t sequence = 0;
  double time = 0.0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  std::uint32_t point_count = 0;
  std::uint32_t item_count = 0;
};

void WriteHeader(const Header& h, Writer* w) {
  CANOPY_REQUIRE(std::isfinite(h.time), "time is not finite: " << h.time);
  CANOPY_REQUIRE(h.origin.allFinite(), "sensor_origin is not finite");
  CANOPY_REQUIRE(h.point_count <= kMaxMessagePoints, "point_count too large: " << h.point_count);
  for (std::uint8_t c : kMagic) w->U8(c);
  w->U8(kMessageVersion);
  w->U8(static_cast<std::uint8_t>(h.type));
  w->U16(0);
  w->U32(0);  // CRC, filled in by Finish.
  w->U32(h.sender);
  w->U32(h.sequence);
  w->F64(h.time);
  for (int i = 0; i < 3; ++i) w->F32(h.origin[i]);
  w->U32(h.point_count);
  w->U32(h.item_count);
}

[[noreturn]] void Fail(MessageErrorCode code, const std::string& what) {
  throw MessageError(code, "map message: " + what);
}

/// Checks magic and version; returns the type byte.
std::uint8_t CheckPrefix(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kMessageHeaderBytes) {
    Fail(MessageErrorCode::kTruncated,
         std::to_string(bytes.size()) + " bytes, shorter than the header");
  }
  for (std::size_t i = 0; i < kMagic.size(); ++i) {
    if (bytes[i] != kMagic[i]) Fail(MessageErrorCode::kBadMagic, "bad magic");
  }
  if (bytes[4] != kMessageVersion) {
    Fail(MessageErrorCode::kBadVersion, "version " + std::to_string(bytes[4]) +
                                            ", expected " + std::to_string(kMessageVersion));
  }
  return bytes[5];
}

/// Validates everything the header can say about the buffer and reads it.
Header ReadHeader(std::span<const std::uint8_t> bytes, MessageType expected,
                  std::size_t item_bytes, Reader* r) {
  const std::uint8_t type = CheckPrefix(bytes);
  if (type != static_cast<std::uint8_t>(expected)) {
    Fail(MessageErrorCode::kWrongType, "type " + std::to_string(type) + ", expected " +
                                           std::to_string(static_cast<int>(expected)));
  }
  for (int i = 0; i < 6; ++i) r->U8();
  const std::uint16_t reserved = r->U16();
  (void)reserved;
  const std::uint32_t stored_crc = r->U32();
  Header h;
  h.type = expected;
  h.sender = r->U32();
  h.sequence = r->U32();
  h.time = r->F64();
  for (int i = 0; i < 3; ++i) h.origin[i] = r->F32();
  h.point_count = r->U32();
  h.item_count = r->U32();
  // Size before checksum, so that a truncated message reports as truncated.
  const std::uint64_t expected_size =
      kMessageHeaderBytes + static_cast<std::uint64_t>(h.item_count) * item_bytes;
  if (bytes.size() < expected_size) {
    Fail(MessageErrorCode::kTruncated, std::to_string(bytes.size()) + " bytes, the header declares " +
                                           std::to_string(expected_size));
  }
  if (bytes.size() > expected_size) {
    Fail(MessageErrorCode::kBadSize, std::to_string(bytes.size()) + " bytes, the header declares " +
                                         std::to_string(expected_size));
  }
  std::uint32_t crc = Crc32(bytes.first(kCrcOffset));
  crc = Crc32(bytes.subspan(kCrcOffset + 4), crc);
  if (crc != stored_crc) Fail(MessageErrorCode::kBadChecksum, "CRC-32 mismatch");
  if (reserved != 0) Fail(MessageErrorCode::kBadValue, "reserved field is not 0");
  if (!std::isfinite(h.time)) Fail(MessageErrorCode::kBadValue, "time is not finite");
  if (!h.origin.allFinite()) Fail(MessageErrorCode::kBadValue, "sensor origin is not finite");
  if (h.point_count > kMaxMessagePoints) {
    Fail(MessageErrorCode::kBadSize, "point count " + std::to_string(h.point_count) +
                                         " exceeds " + std::to_string(kMaxMessagePoints));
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
  Writer w(kMessageHeaderBytes + kGmmComponentBytes * message.components.size());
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
  return w.Finish();
}

MapMessage ParseMapMessage(std::span<const std::uint8_t> bytes) {
  Reader r(bytes);
  const Header h = ReadHeader(bytes, MessageType::kGmm, kGmmComponentBytes, &r);
  if (h.item_count > std::max<std::uint32_t>(h.point_count, 1)) {
    Fail(MessageErrorCode::kBadSize, "more components than points");
  }
  MapMessage m;
  m.sender = h.sender;
  m.sequence = h.sequence;
  m.time = h.time;
  m.sensor_origin = h.origin;
  m.point_count = h.point_count;
  m.components.resize(h.item_count);
  for (std::uint32_t k = 0; k < h.item_count; ++k) {
    GmmComponentF& c = m.components[k];
    c.weight = r.F32();
    for (int i = 0; i < 3; ++i) c.mean[i] = r.F32();
    for (float& v : c.covariance) v = r.F32();
    bool finite = std::isfinite(c.weight) && c.mean.allFinite();
    for (float v : c.covariance) finite = finite && std::isfinite(v);
    if (!finite) Fail(MessageErrorCode::kBadValue, "component " + std::to_string(k) + " not finite");
    if (c.weight < 0.0f || c.weight > 1.0001f) {
      Fail(MessageErrorCode::kBadValue, "component " + std::to_string(k) + " weight out of [0, 1]");
    }
    Eigen::LLT<Eigen::Matrix3d> llt(CovarianceOf(c));
    if (llt.info() != Eigen::Success) {
      Fail(MessageErrorCode::kBadValue, "component " + std::to_string(k) + " covariance not SPD");
    }
  }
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
  Writer w(kMessageHeaderBytes + kRawPointBytes * message.points.size());
  WriteHeader(h, &w);
  for (const Eigen::Vector3f& p : message.points) {
    CANOPY_REQUIRE(p.allFinite(), "point is not finite");
    for (int i = 0; i < 3; ++i) w.F32(p[i]);
  }
  return w.Finish();
}

RawCloudMessage ParseRawCloudMessage(std::span<const std::uint8_t> bytes) {
  Reader r(bytes);
  const Header h = ReadHeader(bytes, MessageType::kRawCloud, kRawPointBytes, &r);
  if (h.item_count != h.point_count) {
    Fail(MessageErrorCode::kBadSize, "point count and item count differ");
  }
  RawCloudMessage m;
  m.sender = h.sender;
  m.sequence = h.sequence;
  m.time = h.time;
  m.sensor_origin = h.origin;
  m.points.resize(h.item_count);
  for (Eigen::Vector3f& p : m.points) {
    for (int i = 0; i < 3; ++i) p[i] = r.F32();
    if (!p.allFinite()) Fail(MessageErrorCode::kBadValue, "point not finite");
  }
  return m;
}

MessageType PeekMessageType(std::span<const std::uint8_t> bytes) {
  const std::uint8_t type = CheckPrefix(bytes);
  if (type != static_cast<std::uint8_t>(MessageType::kGmm) &&
      type != static_cast<std::uint8_t>(MessageType::kRawCloud)) {
    Fail(MessageErrorCode::kWrongType, "unknown type " + std::to_string(type));
  }
  return static_cast<MessageType>(type);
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
