#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "planner/active_sensing/dpso.h"
#include "planner/wire.h"

namespace canopy::planner::active_sensing {

/// A UAV's broadcast group best on the network's dpso channel.
struct DpsoBestMessage {
  int sender = 0;             ///< Transmitting UAV id, [0, 65535].
  int origin = 0;             ///< UAV whose particle group found the candidate, [0, 65535].
  std::uint64_t plan_id = 0;  ///< Planning cycle (tick) the optimisation belongs to.
  int k_index = 0;            ///< Index k of the time t_k being optimised, [0, 65535].
  double cost = 0.0;          ///< J at theta as the origin computed it.
  std::vector<double> theta;  ///< N yaws, rad, N in [1, 65535].
};

/// Wire format, little-endian, fixed layout:
///   u32 magic 'DPSB' (0x42535044), u8 version (1), u8 encoding (DpsoYawEncoding),
///   u16 sender, u16 origin, u16 k_index, u16 N, u64 plan_id, f64 cost,
///   N x (f64 or f32) yaws.
/// 30 bytes of header; 30 + 8 N bytes as float64 (62 for N = 4), 30 + 4 N as float32. Yaws are
/// not re-wrapped on parsing (a float32 yaw may lie up to 1e-6 rad outside [-pi, pi)).
/// Throws std::invalid_argument on out-of-range ids, an empty theta or non-finite values.
std::vector<std::uint8_t> SerializeDpsoBest(const DpsoBestMessage& message,
                                            DpsoYawEncoding encoding);

/// Serialized size in bytes of a message with `num_yaws` yaws.
std::size_t DpsoBestMessageSize(int num_yaws, DpsoYawEncoding encoding);

/// Parses bytes from SerializeDpsoBest (either encoding). Rejected (wire::ParseError, never an
/// exception): wrong magic (kBadMagic) or version (kBadVersion), an unknown encoding byte
/// (kBadValue), fewer bytes than the header and its N announce (kTruncated) or more
/// (kBadSize), N = 0, a non-finite cost or yaw, or a yaw outside [-pi, pi] by more than 1e-6
/// (kBadValue). Never reads past `bytes`.
wire::Parsed<DpsoBestMessage> ParseDpsoBest(std::span<const std::uint8_t> bytes);

}  // namespace canopy::planner::active_sensing
