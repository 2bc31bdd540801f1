#include "planner/mapping/map_message.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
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
  std::uint8_t mean_exponent = 0;
};

void WriteHeader(const Header& h, wire::Writer* w) {
  CANOPY_REQUIRE(std::isfinite(h.time), "time is not finite: " << h.time);
  CANOPY_REQUIRE(h.origin.allFinite(), "sensor_origin is not finite");
  CANOPY_REQUIRE(h.point_count <= kMaxMessagePoints, "point_count too large: " << h.point_count);
  w->Bytes(kMagic);
  w->U8(kMessageVersion);
  w->U8(static_cast<std::uint8_t>(h.type));
  w->U8(h.mean_exponent);
  w->U8(0);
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
  Header h;
  h.type = expected;
  h.mean_exponent = r->U8();
  const std::uint8_t reserved = r->U8();
  const std::uint32_t stored_crc = r->U32();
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
  const std::uint8_t max_exponent = expected == MessageType::kGmm ? kMaxMeanExponent : 0;
  if (h.mean_exponent > max_exponent) {
    return wire::MakeError(parser, wire::ErrorCode::kBadValue,
                           "mean exponent " + std::to_string(h.mean_exponent) + " above " +
                               std::to_string(max_exponent));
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

// A rotation code is valid when its vector part lies in the unit ball: 127^2 at most.
constexpr int kRotationScale = 127;
bool RotationCodeValid(const std::array<std::int8_t, 3>& q) {
  int n2 = 0;
  for (std::int8_t v : q) n2 += static_cast<int>(v) * static_cast<int>(v);
  return n2 <= kRotationScale * kRotationScale;
}

double SigmaOf(std::uint8_t code) {
  return kMinComponentSigma *
         std::pow(kMaxComponentSigma / kMinComponentSigma, static_cast<double>(code) / 255.0);
}

std::uint8_t SigmaCode(double sigma) {
  const double u =
      std::log(std::clamp(sigma, kMinComponentSigma, kMaxComponentSigma) / kMinComponentSigma) /
      std::log(kMaxComponentSigma / kMinComponentSigma);
  return static_cast<std::uint8_t>(std::lround(std::clamp(u, 0.0, 1.0) * 255.0));
}

// The 24 rotations that map the coordinate axes onto themselves (signed permutations with
// determinant +1).
std::array<Eigen::Matrix3d, 24> AxisRotations() {
  std::array<Eigen::Matrix3d, 24> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  int n = 0;
  for (const auto& perm : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d p = Eigen::Matrix3d::Zero();
      for (int j = 0; j < 3; ++j) p(perm[j], j) = (signs >> j) & 1 ? -1.0 : 1.0;
      if (p.determinant() > 0.0) out[static_cast<std::size_t>(n++)] = p;
    }
  }
  return out;
}

// A covariance as principal axes and standard deviations. Of the 24 equivalent axis frames
// (axes reordered and flipped) the one closest to W is taken, so that the quaternion's w is
// at least cos(31.4 deg) and its quantised vector part keeps the rotation to about a degree.
void EncodeCovariance(const Eigen::Matrix3d& covariance, QuantizedComponent* c) {
  static const std::array<Eigen::Matrix3d, 24> kAxisRotations = AxisRotations();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 *
                                                           (covariance + covariance.transpose()));
  CANOPY_REQUIRE(eig.info() == Eigen::Success, "component covariance has no eigen-decomposition");
  Eigen::Matrix3d axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  const Eigen::Vector3d variances = eig.eigenvalues();
  std::size_t best = 0;
  double best_trace = -4.0;
  for (std::size_t k = 0; k < kAxisRotations.size(); ++k) {
    const double trace = (axes * kAxisRotations[k]).trace();
    if (trace > best_trace + 1e-12) {
      best_trace = trace;
      best = k;
    }
  }
  const Eigen::Matrix3d& p = kAxisRotations[best];
  const Eigen::Matrix3d frame = axes * p;
  // Variance along new axis j: the old axis that p maps onto it.
  for (int j = 0; j < 3; ++j) {
    int i = 0;
    while (p(i, j) == 0.0) ++i;
    c->log_sigma[static_cast<std::size_t>(j)] = SigmaCode(std::sqrt(std::max(variances[i], 0.0)));
  }
  Eigen::Quaterniond q(frame);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  std::array<int, 3> v = {static_cast<int>(std::lround(q.x() * kRotationScale)),
                          static_cast<int>(std::lround(q.y() * kRotationScale)),
                          static_cast<int>(std::lround(q.z() * kRotationScale))};
  // w >= cos(31.4 deg) leaves |v| <= 0.53: the rounded code stays in the unit ball.
  for (std::size_t i = 0; i < 3; ++i) c->rotation[i] = static_cast<std::int8_t>(v[i]);
  CANOPY_CHECK(RotationCodeValid(c->rotation));
}

Eigen::Matrix3d DecodeCovariance(const QuantizedComponent& c) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i)
    v[i] = static_cast<double>(c.rotation[static_cast<std::size_t>(i)]) / kRotationScale;
  const double w = std::sqrt(std::max(0.0, 1.0 - v.squaredNorm()));
  const Eigen::Matrix3d r =
      Eigen::Quaterniond(w, v.x(), v.y(), v.z()).normalized().toRotationMatrix();
  Eigen::Vector3d var;
  for (int j = 0; j < 3; ++j)
    var[j] = std::pow(SigmaOf(c.log_sigma[static_cast<std::size_t>(j)]), 2);
  const Eigen::Matrix3d s = r * var.asDiagonal() * r.transpose();
  return 0.5 * (s + s.transpose());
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
  CANOPY_REQUIRE(message.mean_exponent <= kMaxMeanExponent,
                 "mean exponent " << static_cast<int>(message.mean_exponent));
  Header h;
  h.type = MessageType::kGmm;
  h.sender = message.sender;
  h.sequence = message.sequence;
  h.time = message.time;
  h.origin = message.sensor_origin;
  h.point_count = message.point_count;
  h.item_count = static_cast<std::uint32_t>(message.components.size());
  h.mean_exponent = message.mean_exponent;
  wire::Writer w(kMessageHeaderBytes + kGmmComponentBytes * message.components.size());
  WriteHeader(h, &w);
  for (const QuantizedComponent& c : message.components) {
    CANOPY_REQUIRE(RotationCodeValid(c.rotation), "rotation code outside the unit ball");
    w.U16(c.weight);
    for (std::int16_t m : c.mean) w.U16(static_cast<std::uint16_t>(m));
    for (std::uint8_t l : c.log_sigma) w.U8(l);
    for (std::int8_t q : c.rotation) w.U8(static_cast<std::uint8_t>(q));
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
  m.mean_exponent = h->mean_exponent;
  m.components.resize(h->item_count);
  for (std::uint32_t k = 0; k < h->item_count; ++k) {
    QuantizedComponent& c = m.components[k];
    c.weight = r.U16();
    for (std::int16_t& v : c.mean) v = static_cast<std::int16_t>(r.U16());
    for (std::uint8_t& v : c.log_sigma) v = r.U8();
    for (std::int8_t& v : c.rotation) v = static_cast<std::int8_t>(r.U8());
    if (!RotationCodeValid(c.rotation)) {
      return wire::MakeError(kParseMap, wire::ErrorCode::kBadValue,
                             "component " + std::to_string(k) + " rotation outside the unit ball");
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
  const Eigen::Vector3d origin = m.sensor_origin.cast<double>();
  double reach = 0.0;  // largest |mean - origin| per axis
  for (const Gaussian3& g : gmm.components) {
    CANOPY_REQUIRE(g.mean.allFinite() && g.covariance.allFinite() && std::isfinite(g.weight),
                   "component is not finite");
    reach = std::max(reach, (g.mean - origin).cwiseAbs().maxCoeff());
  }
  int e = kMaxMeanExponent;
  while (e > 0 && reach * std::ldexp(1.0, e) > 32767.0) --e;
  CANOPY_REQUIRE(reach * std::ldexp(1.0, e) <= 32767.0,
                 "a mean is " << reach << " m from the sensor");
  m.mean_exponent = static_cast<std::uint8_t>(e);
  m.components.reserve(gmm.components.size());
  for (const Gaussian3& g : gmm.components) {
    QuantizedComponent c;
    c.weight = static_cast<std::uint16_t>(std::lround(std::clamp(g.weight, 0.0, 1.0) * 65535.0));
    for (int i = 0; i < 3; ++i) {
      c.mean[static_cast<std::size_t>(i)] =
          static_cast<std::int16_t>(std::lround((g.mean[i] - origin[i]) * std::ldexp(1.0, e)));
    }
    EncodeCovariance(g.covariance, &c);
    m.components.push_back(c);
  }
  return m;
}

Gmm ToGmm(const MapMessage& message) {
  Gmm gmm;
  gmm.components.reserve(message.components.size());
  const Eigen::Vector3d origin = message.sensor_origin.cast<double>();
  const double unit = std::ldexp(1.0, -static_cast<int>(message.mean_exponent));
  for (const QuantizedComponent& c : message.components) {
    Gaussian3 g;
    g.weight = static_cast<double>(c.weight) / 65535.0;
    for (int i = 0; i < 3; ++i) {
      g.mean[i] = origin[i] + unit * static_cast<double>(c.mean[static_cast<std::size_t>(i)]);
    }
    g.covariance = DecodeCovariance(c);
    gmm.components.push_back(g);
  }
  return gmm;
}

}  // namespace canopy::planner::mapping
