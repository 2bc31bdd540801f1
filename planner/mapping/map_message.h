#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/mapping/gmm.h"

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

/// Why a byte buffer was rejected.
enum class MessageErrorCode {
  kTruncated,    ///< Shorter than the header or than the payload it declares.
  kBadMagic,     ///< Not a Canopy map message.
  kBadVersion,   ///< Another wire-format version.
  kWrongType,    ///< Type byte unknown or not the one asked for.
  kBadChecksum,  ///< CRC-32 mismatch (corrupted bytes).
  kBadSize,      ///< Length disagrees with the declared counts, or counts out of range.
  kBadValue,     ///< Non-finite numbers, negative weight, covariance not SPD.
};

/// Thrown by the Parse* functions for malformed bytes; nothing is read out of bounds.
class MessageError : public std::runtime_error {
 public:
  MessageError(MessageErrorCode code, const std::string& what)
      : std::runtime_error(what), code_(code) {}
  MessageErrorCode code() const { return code_; }

 private:
  MessageErrorCode code_;
};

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
/// Throws MessageError on malformed bytes.
MapMessage ParseMapMessage(std::span<const std::uint8_t> bytes);

/// Exactly kMessageHeaderBytes + 12 N bytes.
std::vector<std::uint8_t> SerializeRawCloudMessage(const RawCloudMessage& message);
/// Throws MessageError on malformed bytes.
RawCloudMessage ParseRawCloudMessage(std::span<const std::uint8_t> bytes);

/// The type byte of a buffer that at least starts like a map message (magic and version);
/// throws MessageError otherwise. Does not validate the rest.
MessageType PeekMessageType(std::span<const std::uint8_t> bytes);

/// Rounds a mixture to a message (float32 values).
MapMessage FromGmm(const Gmm& gmm, std::uint32_t sender, std::uint32_t sequence, double time,
                   const Eigen::Vector3d& sensor_origin_W, std::uint32_t point_count);
/// The mixture a message carries, in double.
Gmm ToGmm(const MapMessage& message);

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of a byte range.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace canopy::planner::mapping
