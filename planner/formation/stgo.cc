#include "planner/formation/stgo.h"

#include <array>
#include <cmath>
#include <string>

#include "common/check.h"

namespace canopy::planner::formation {
namespace {

constexpr std::array<std::uint8_t, 2> kMagic = {'F', 'C'};
constexpr std::size_t kHeaderBytes = 36;
constexpr std::size_t kPointBytes = 24;
constexpr std::uint32_t kMaxAgents = 1024;
constexpr std::uint32_t kMaxControlPoints = 100000;
constexpr const char* kParser = "ParseFormationCandidate";

wire::ParseError Fail(wire::ErrorCode code, const std::string& detail) {
  return wire::MakeError(kParser, code, detail);
}

}  // namespace

std::vector<std::uint8_t> SerializeFormationCandidate(const FormationCandidate& c) {
  CANOPY_REQUIRE(
      c.num_agents >= 1 && c.num_control_points >= 4,
      "num_agents = " << c.num_agents << ", num_control_points = " << c.num_control_points);
  CANOPY_REQUIRE(
      c.control_points.size() == static_cast<std::size_t>(c.num_agents) * c.num_control_points,
      "control_points has " << c.control_points.size() << " entries");
  wire::Writer w(kHeaderBytes + kPointBytes * c.control_points.size());
  w.Bytes(kMagic);
  w.U8(kFormationCandidateVersion);
  w.U8(0);  // reserved
  w.U32(c.tick);
  w.U32(c.sender);
  w.F64(c.cost);
  w.U32(static_cast<std::uint32_t>(c.num_agents));
  w.U32(static_cast<std::uint32_t>(c.num_control_points));
  w.F64(c.dt);
  for (const Eigen::Vector3d& p : c.control_points) {
    w.F64(p.x());
    w.F64(p.y());
    w.F64(p.z());
  }
  return w.Finish();
}

wire::Parsed<FormationCandidate> ParseFormationCandidate(std::span<const std::uint8_t> bytes) {
  wire::Reader r(bytes);
  if (auto error = wire::ReadPrefix(&r, kMagic, kFormationCandidateVersion, kParser)) {
    return *std::move(error);
  }
  const std::uint8_t reserved = r.U8();
  FormationCandidate c;
  c.tick = r.U32();
  c.sender = r.U32();
  c.cost = r.F64();
  const std::uint32_t num_agents = r.U32();
  const std::uint32_t num_points = r.U32();
  c.dt = r.F64();
  if (!r.ok()) {
    return Fail(wire::ErrorCode::kTruncated, "header: " + std::to_string(bytes.size()) +
                                                 " bytes of " + std::to_string(kHeaderBytes));
  }
  if (reserved != 0) return Fail(wire::ErrorCode::kBadValue, "reserved byte not zero");
  if (num_agents < 1 || num_agents > kMaxAgents) {
    return Fail(wire::ErrorCode::kBadSize, "num_agents " + std::to_string(num_agents));
  }
  if (num_points < 4 || num_points > kMaxControlPoints) {
    return Fail(wire::ErrorCode::kBadSize, "num_control_points " + std::to_string(num_points));
  }
  if (!(c.dt > 0.0) || !std::isfinite(c.dt)) return Fail(wire::ErrorCode::kBadValue, "dt");
  const std::size_t count = static_cast<std::size_t>(num_agents) * num_points;
  if (r.remaining() != kPointBytes * count) {
    return Fail(r.remaining() < kPointBytes * count ? wire::ErrorCode::kTruncated
                                                    : wire::ErrorCode::kBadSize,
                std::to_string(bytes.size()) + " bytes, expected " +
                    std::to_string(kHeaderBytes + kPointBytes * count));
  }
  c.num_agents = static_cast<int>(num_agents);
  c.num_control_points = static_cast<int>(num_points);
  c.control_points.resize(count);
  for (Eigen::Vector3d& p : c.control_points) {
    p.x() = r.F64();
    p.y() = r.F64();
    p.z() = r.F64();
    if (!p.allFinite()) return Fail(wire::ErrorCode::kBadValue, "non-finite control point");
  }
  CANOPY_CHECK(r.ok() && r.AtEnd());
  return c;
}

std::optional<std::size_t> SelectLowestCost(std::span<const FormationCandidate> candidates,
                                            std::uint32_t tick) {
  std::optional<std::size_t> best;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const FormationCandidate& c = candidates[k];
    if (c.tick != tick || !std::isfinite(c.cost)) continue;
    if (!best) {
      best = k;
      continue;
    }
    const FormationCandidate& b = candidates[*best];
    if (c.cost < b.cost || (c.cost == b.cost && c.sender < b.sender)) best = k;
  }
  return best;
}

FormationCandidate MakeFormationCandidate(std::uint32_t tick, std::uint32_t sender, double cost,
                                          const std::vector<UniformBspline>& trajectories) {
  CANOPY_REQUIRE(!trajectories.empty(), "trajectories is empty");
  FormationCandidate c;
  c.tick = tick;
  c.sender = sender;
  c.cost = cost;
  c.num_agents = static_cast<int>(trajectories.size());
  c.num_control_points = trajectories.front().num_control_points();
  c.dt = trajectories.front().dt();
  for (const UniformBspline& b : trajectories) {
    CANOPY_REQUIRE(b.num_control_points() == c.num_control_points && b.dt() == c.dt,
                   "trajectories differ in point count or dt");
    for (int j = 0; j < b.num_control_points(); ++j)
      c.control_points.push_back(b.control_points().col(j));
  }
  return c;
}

std::vector<UniformBspline> TrajectoriesOf(const FormationCandidate& c) {
  CANOPY_REQUIRE(
      c.num_agents >= 1 && c.num_control_points >= 4 &&
          c.control_points.size() == static_cast<std::size_t>(c.num_agents) * c.num_control_points,
      "inconsistent candidate");
  std::vector<UniformBspline> out;
  for (int i = 0; i < c.num_agents; ++i) {
    Eigen::Matrix3Xd q(3, c.num_control_points);
    for (int j = 0; j < c.num_control_points; ++j) {
      q.col(j) = c.control_points[static_cast<std::size_t>(i) * c.num_control_points + j];
    }
    out.emplace_back(q, c.dt);
  }
  return out;
}

}  // namespace canopy::planner::formation
