#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "planner/wire.h"

namespace canopy::planner {

/// Start-state message of a planning tick: one UAV's planned state at the tick's plan start.
struct StateMessage {
  std::uint32_t sender = 0, tick = 0;
  double t = 0.0;  ///< Plan start time, s.
  Eigen::Vector3d p_W, v_W, a_W;
};

/// Emergency stop: every UAV brakes along the plan it flew just before `t`, from t_brake on.
struct StopMessage {
  std::uint32_t sender = 0, tick = 0;
  double t = 0.0;        ///< Stop time: the plan in force before it is braked, s.
  double t_brake = 0.0;  ///< When the brake starts, s, >= t (later: so that every UAV hears
                         ///< the stop before it takes effect).
};

/// A UAV's answer for a planning tick without a candidate (no safe result, or the goal
/// reached): with it, a receiver knows it has heard every UAV for the tick.
struct DeclineMessage {
  std::uint32_t sender = 0, tick = 0;
  double t = 0.0;  ///< Plan start time of the tick, s.
};

/// Wire sizes, bytes (what the network counts).
inline constexpr std::size_t kStateMessageBytes = 92;
inline constexpr std::size_t kStopMessageBytes = 28;
inline constexpr std::size_t kDeclineMessageBytes = 20;

/// Little-endian bytes: magic "CST", version (u8 = 1), sender (u32), tick (u32), t (f64), then
/// p_W, v_W, a_W as 9 f64; kStateMessageBytes in all.
std::vector<std::uint8_t> SerializeStateMessage(std::uint32_t sender, std::uint32_t tick, double t,
                                                const Eigen::Vector3d& p_W,
                                                const Eigen::Vector3d& v_W,
                                                const Eigen::Vector3d& a_W);
/// Parses SerializeStateMessage's bytes. Rejected: another magic or version, a length other
/// than kStateMessageBytes, a non-finite t or state. Never reads out of bounds.
wire::Parsed<StateMessage> ParseStateMessage(std::span<const std::uint8_t> bytes);

/// Little-endian bytes: magic "CES", version (u8 = 2), sender (u32), tick (u32), t (f64),
/// t_brake (f64); kStopMessageBytes in all.
std::vector<std::uint8_t> SerializeStopMessage(std::uint32_t sender, std::uint32_t tick, double t,
                                               double t_brake);
/// A stop that brakes at once: t_brake = t.
std::vector<std::uint8_t> SerializeStopMessage(std::uint32_t sender, std::uint32_t tick, double t);
/// Parses SerializeStopMessage's bytes. Rejected: another magic or version, a length other than
/// kStopMessageBytes, a non-finite t or t_brake, t_brake < t. Never reads out of bounds.
wire::Parsed<StopMessage> ParseStopMessage(std::span<const std::uint8_t> bytes);
/// True when the bytes start with a stop message's magic (stop, decline and candidate
/// messages share the consensus channel); says nothing about the rest.
bool IsStopMessage(std::span<const std::uint8_t> bytes);

/// Little-endian bytes: magic "CND", version (u8 = 1), sender (u32), tick (u32), t (f64);
/// kDeclineMessageBytes in all.
std::vector<std::uint8_t> SerializeDeclineMessage(std::uint32_t sender, std::uint32_t tick,
                                                  double t);
/// Parses SerializeDeclineMessage's bytes. Rejected: another magic or version, a length other
/// than kDeclineMessageBytes, a non-finite t. Never reads out of bounds.
wire::Parsed<DeclineMessage> ParseDeclineMessage(std::span<const std::uint8_t> bytes);
/// True when the bytes start with a decline message's magic.
bool IsDeclineMessage(std::span<const std::uint8_t> bytes);

}  // namespace canopy::planner
