#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "planner/mapping/gmm.h"
#include "planner/wire.h"

namespace canopy::planner::mapping {

/// Wire format (little-endian), version 2. Header, 48 bytes:
///   0  u8[4] magic "CNPM"        4 u8 version (2)     5 u8 type (1 GMM, 2 raw cloud)
///   6  u8 mean exponent e (GMM; 0 for raw)            7 u8 reserved (0)
///   8  u32 CRC-32 (IEEE) of every byte except bytes 8..11
///   12 u32 sender                16 u32 sequence      20 f64 time (s, sim time)
///   28 f32[3] sensor origin (W, m)                    40 u32 point count
///   44 u32 item count (K components, or points of a raw cloud)
/// GMM payload: K x 14 bytes, a quantised component (QuantizedComponent): u16 weight x 65535,
/// i16[3] mean - sensor origin in units of 2^-e m, u8[3] log standard deviations along the
/// principal axes, i8[3] the vector part x 127 of the principal axes' rotation (a unit
/// quaternion with w >= 0). Raw payload: N x 12 bytes, f32[3] per point (W, m).
inline constexpr std::size_t kMessageHeaderBytes = 48;
inline constexpr std::size_t kGmmComponentBytes = 14;
inline constexpr std::size_t kRawPointBytes = 12;
inline constexpr std::uint8_t kMessageVersion = 2;
/// Largest point count a message may declare (a 640 x 480 frame has 307,200 pixels).
inline constexpr std::uint32_t kMaxMessagePoints = 1u << 20;
/// Range of the standard deviations a component can carry, m (log-spaced in 255 steps of
/// 3.7 %); a component's are clamped to it.
inline constexpr double kMinComponentSigma = 1e-3;
inline constexpr double kMaxComponentSigma = 10.0;
/// Largest mean exponent: means to 2^-16 m (15 um) of the sensor origin, within 0.5 m of it.
inline constexpr std::uint8_t kMaxMeanExponent = 16;

/// Message types (header byte 5).
enum class MessageType : std::uint8_t { kGmm = 1, kRawCloud = 2 };

/// One mixture component as it travels: its quantised codes. Every receiver decodes the same
/// codes to the same double values (ToGmm), so the codes, not the floats, are the message.
struct QuantizedComponent {
  std::uint16_t weight = 0;                 ///< weight x 65535, rounded.
  std::array<std::int16_t, 3> mean{};       ///< (mean - sensor origin) x 2^e, rounded.
  std::array<std::uint8_t, 3> log_sigma{};  ///< Principal standard deviations, log-spaced.
  std::array<std::int8_t, 3> rotation{};    ///< Quaternion vector part x 127 (w >= 0).
  bool operator==(const QuantizedComponent&) const = default;
};

/// A GMM map message (PAPER.md sec. 1): one frame of one UAV.
struct MapMessage {
  std::uint32_t sender = 0;                                   ///< UAV id.
  std::uint32_t sequence = 0;                                 ///< Per-sender frame counter.
  double time = 0.0;                                          ///< Sim time of the frame, s.
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();    ///< Camera position, W, m.
  std::uint32_t point_count = 0;                              ///< Points the GMM was fit to.
  std::uint8_t mean_exponent = 0;                             ///< e: means in units of 2^-e m.
  std::vector<QuantizedComponent> components;
  bool operator==(const MapMessage&) const = default;
};

/// The raw-cloud baseline message: same header, the downsampled points as float32.
struct RawCloudMessage {
  std::uint32_t sender = 0;
  std::uint32_t sequence = 0;
  double time = 0.0;                                          ///< s.
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();    ///< W, m.
  std::vector<Eigen::Vector3f> points;                        ///< W, m.
  bool operator==(const RawCloudMessage&) const = default;
};

/// Exactly kMessageHeaderBytes + 14 K bytes. Throws std::invalid_argument when a field cannot
/// be encoded (non-finite values, too many components or points, a mean exponent above
/// kMaxMeanExponent, a rotation code outside the unit ball).
std::vector<std::uint8_t> SerializeMapMessage(const MapMessage& message);
/// Parses SerializeMapMessage's bytes. Rejected (wire::ParseError, never an exception), in
/// this order: another magic (kBadMagic) or version (kBadVersion), fewer bytes than the header
/// (kTruncated), a type byte other than kGmm (kWrongType), fewer bytes than the header declares
/// (kTruncated) or more (kBadSize), a CRC mismatch (kBadChecksum), a non-zero reserved field, a
/// non-finite time or sensor origin, a mean exponent above kMaxMeanExponent (kBadValue), a point
/// count above kMaxMessagePoints or more components than points (kBadSize), a rotation code
/// outside the unit ball (kBadValue). Never reads out of bounds.
wire::Parsed<MapMessage> ParseMapMessage(std::span<const std::uint8_t> bytes);

/// Exactly kMessageHeaderBytes + 12 N bytes.
std::vector<std::uint8_t> SerializeRawCloudMessage(const RawCloudMessage& message);
/// Parses SerializeRawCloudMessage's bytes; rejected as ParseMapMessage's (type kRawCloud),
/// then a point count that differs from the item count (kBadSize) or a non-finite point
/// (kBadValue).
wire::Parsed<RawCloudMessage> ParseRawCloudMessage(std::span<const std::uint8_t> bytes);

/// The type of a buffer that starts like a map message: at least kMessageHeaderBytes long,
/// magic, version and a known type byte (else kBadMagic, kBadVersion, kTruncated or
/// kWrongType). Does not validate the rest: parse it with the Parse* function of its type.
wire::Parsed<MessageType> PeekMessageType(std::span<const std::uint8_t> bytes);

/// Quantises a mixture to a message. Means are kept to half a unit of 2^-e m, e the largest
/// exponent (at most kMaxMeanExponent) at which every mean fits; weights to 1/131070; each
/// covariance as its principal axes (a rotation, to about 0.5 degrees) and standard deviations
/// (to 1.9 %, clamped to [kMinComponentSigma, kMaxComponentSigma]). Throws
/// std::invalid_argument on non-finite input or means too far from the sensor (2^15 m).
MapMessage FromGmm(const Gmm& gmm, std::uint32_t sender, std::uint32_t sequence, double time,
                   const Eigen::Vector3d& sensor_origin_W, std::uint32_t point_count);
/// The mixture a message carries, decoded in double (symmetric, positive-definite covariances).
Gmm ToGmm(const MapMessage& message);

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of a byte range.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace canopy::planner::mapping
