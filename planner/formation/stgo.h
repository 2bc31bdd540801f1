#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "planner/formation/uniform_bspline.h"
#include "planner/wire.h"

namespace canopy::planner::formation {

/// One UAV's STGO result at a planning tick (Peng et al. Sec. V): all agents' control points
/// and the cost on the sender's map. Control points are agent-major: agent i's point j is
/// control_points[i * num_control_points + j], W, m.
struct FormationCandidate {
  std::uint32_t tick = 0;      ///< Synchronous planning tick.
  std::uint32_t sender = 0;    ///< Sending UAV's id.
  double cost = 0.0;           ///< Eq. (6) on the sender's map (non-finite: failed solve).
  int num_agents = 0;          ///< >= 1.
  int num_control_points = 0;  ///< Per agent, >= 4.
  double dt = 0.0;             ///< Knot interval, s, > 0.
  std::vector<Eigen::Vector3d> control_points;  ///< num_agents * num_control_points entries.
  bool operator==(const FormationCandidate&) const = default;
};

/// Wire format version written by SerializeFormationCandidate.
inline constexpr std::uint8_t kFormationCandidateVersion = 1;

/// Little-endian bytes: magic "FC", version (u8), reserved (u8 = 0), tick (u32), sender (u32),
/// cost (f64), num_agents (u32), num_control_points (u32), dt (f64), then the control points as
/// 3 f64 each. 36 + 24 * num_agents * num_control_points bytes; that size is what the network
/// counts. Throws std::invalid_argument on an inconsistent candidate.
std::vector<std::uint8_t> SerializeFormationCandidate(const FormationCandidate& candidate);

/// Parses bytes written by SerializeFormationCandidate. Rejected (wire::ParseError, never an
/// exception): wrong magic (kBadMagic) or version (kBadVersion), a non-zero reserved byte
/// (kBadValue), counts out of range [1, 1024] agents and [4, 100000] points (kBadSize), a
/// non-positive or non-finite dt (kBadValue), fewer bytes than declared (kTruncated) or more
/// (kBadSize), non-finite control points (kBadValue). Never reads past the end of `bytes`.
wire::Parsed<FormationCandidate> ParseFormationCandidate(std::span<const std::uint8_t> bytes);

/// STGO selection: index of the candidate of `tick` with the lowest finite cost, ties broken by
/// the lowest sender id (then the lowest index). Candidates of other ticks and non-finite costs
/// never win. nullopt when none qualifies (keep the current trajectory).
std::optional<std::size_t> SelectLowestCost(std::span<const FormationCandidate> candidates,
                                            std::uint32_t tick);

/// Candidate from trajectories (one per agent, same point count and dt).
FormationCandidate MakeFormationCandidate(std::uint32_t tick, std::uint32_t sender, double cost,
                                          const std::vector<UniformBspline>& trajectories);

/// The trajectories a candidate describes, one per agent.
std::vector<UniformBspline> TrajectoriesOf(const FormationCandidate& candidate);

}  // namespace canopy::planner::formation
