#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "planner/mapping/gmm.h"
#include "planner/wire.h"

namespace canopy::planner::mapping {

/// Wire format (little-endian), version 1. Header, 48 bytes:
///   0  u8[4] magic "CNPM"        4 u8 version (1)     5 u8 type (1 GMM, 2 raw cloud)
///   6  u16 reserved (0)          8 u32 CRC-32 (IEEE) of every byte except bytes 8..11
///   12 u32 sender                16 u32 sequence      20 f64 time (s, sim time)
///   28 f32[3] sensor origin (W, m)                    40 u32 point count
///   44 u32 item count (K components, or points of a raw cloud)
/// GMM payload: K x 40 bytes: f32 weight, f32[3] mean (W, m), f32[6] covariance
/// (xx, xy, xz, yy, yz, zz, m^2). Raw payload: N x 12 bytes, f32[3] per point (W, m).
inline constexpr std::size_t kMessageHeaderBytes = 48;
inline constexpr std::size_t kGmmComponentBytes = 40;
inline constexpr std::size_t kRawPointBytes = 12;
inline constexpr std::uint8_t kMessageVersion = 1;
/// Largest point count a message may declare (a 640 x 480 frame has 307,200 pixels).
inline constexpr std::uint32_t kMaxMessagePoints = 1u << 20;

/// Message types (header byte 5).
enum class MessageType : std::uint8_t { kGmm = 1, kRawCloud = 2 };

/// One mixture component as it travels: float32 weight, mean and unique covariance entries.
struct GmmComponentF {
  float weight = 0.0f;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();            ///< W, m.
  std::array<float, 6> covariance{};                          ///< xx, xy, xz, yy, yz, zz, m^2.
  bool operator==(const GmmComponentF&) const = default;
};

/// A GMM map message (PAPER.md sec. 1): one frame of one UAV.
struct MapMessage {
  std::uint32_t sender = 0;                                   ///< UAV id.
  std::uint32_t sequence = 0;                                 ///< Per-sender frame counter.
  double time = 0.0;                                          ///< Sim time of the frame, s.
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();    ///< Camera position, W, m.
  std::uint32_t point_count = 0;                              ///< Points the GMM was fit to.
  std::vector<GmmComponentF> components;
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

/// Exactly kMessageHeaderBytes + 40 K bytes. Throws std::invalid_argument when a field cannot
/// be encoded (non-finite values, too many components or points).
std::vector<std::uint8_t> SerializeMapMessage(const MapMessage& message);
/// Parses SerializeMapMessage's bytes. Rejected (wire::ParseError, never an exception), in
/// this order: another magic (kBadMagic) or version (kBadVersion), fewer bytes than the header
/// (kTruncated), a type byte other than kGmm (kWrongType), fewer bytes than the header declares
/// (kTruncated) or more (kBadSize), a CRC mismatch (kBadChecksum), a non-zero reserved field, a
/// non-finite time or sensor origin (kBadValue), a point count above kMaxMessagePoints or more
/// components than points (kBadSize), a component with non-finite values, a weight outside
/// [0, 1.0001] or a covariance that is not SPD (kBadValue). Never reads out of bounds.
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

/// Rounds a mixture to a message (float32 values).
MapMessage FromGmm(const Gmm& gmm, std::uint32_t sender, std::uint32_t sequence, double time,
                   const Eigen::Vector3d& sensor_origin_W, std::uint32_t point_count);
/// The mixture a message carries, in double.
Gmm ToGmm(const MapMessage& message);

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of a byte range.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace canopy::planner::mapping
