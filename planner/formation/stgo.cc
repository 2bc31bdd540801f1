#include "planner/formation/stgo.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "common/check.h"

namespace canopy::planner::formation {
namespace {

constexpr std::size_t kHeaderBytes = 36;
constexpr std::uint32_t kMaxAgents = 1024;
constexpr std::uint32_t kMaxControlPoints = 100000;

void PutU32(std::uint32_t v, std::vector<std::uint8_t>* out) {
  for (int b = 0; b < 4; ++b) out->push_back(static_cast<std::uint8_t>(v >> (8 * b)));
}
void PutF64(double v, std::vector<std::uint8_t>* out) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int b = 0; b < 8; ++b) out->push_back(static_cast<std::uint8_t>(u >> (8 * b)));
}
std::uint32_t GetU32(std::span<const std::uint8_t> bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int b = 0; b < 4; ++b) v |= static_cast<std::uint32_t>(bytes[at + b]) << (8 * b);
  return v;
}
double GetF64(std::span<const std::uint8_t> bytes, std::size_t at) {
  std::uint64_t v = 0;
  for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(bytes[at + b]) << (8 * b);
  return std::bit_cast<double>(v);
}

std::optional<FormationCandidate> Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "ParseFormationCandidate: " + message;
  return std::nullopt;
}

}  // namespace

std::vector<std::uint8_t> SerializeFormationCandidate(const FormationCandidate& c) {
  CANOPY_REQUIRE(
      c.num_agents >= 1 && c.num_control_points >= 4,
      "num_agents = " << c.num_agents << ", num_control_points = " << c.num_control_points);
  CANOPY_REQUIRE(
      c.control_points.size() == static_cast<std::size_t>(c.num_agents) * c.num_control_points,
      "control_points has " << c.control_points.size() << " entries");
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + 24 * c.control_points.size());
  out.push_back('F');
  out.push_back('C');
  out.push_back(kFormationCandidateVersion);
  out.push_back(0);
  PutU32(c.tick, &out);
  PutU32(c.sender, &out);
  PutF64(c.cost, &out);
  PutU32(static_cast<std::uint32_t>(c.num_agents), &out);
  PutU32(static_cast<std::uint32_t>(c.num_control_points), &out);
  PutF64(c.dt, &out);
  for (const Eigen::Vector3d& p : c.control_points) {
    PutF64(p.x(), &out);
    PutF64(p.y(), &out);
    PutF64(p.z(), &out);
  }
  return out;
}

std::optional<FormationCandidate> ParseFormationCandidate(std::span<const std::uint8_t> bytes,
                                                          std::string* error) {
  if (bytes.size() < kHeaderBytes) {
    return Fail(error, "truncated header (" + std::to_string(bytes.size()) + " bytes)");
  }
  if (bytes[0] != 'F' || bytes[1] != 'C') return Fail(error, "bad magic");
  if (bytes[2] != kFormationCandidateVersion) {
    return Fail(error, "unsupported version " + std::to_string(bytes[2]));
  }
  if (bytes[3] != 0) return Fail(error, "reserved byte not zero");
  FormationCandidate c;
  c.tick = GetU32(bytes, 4);
  c.sender = GetU32(bytes, 8);
  c.cost = GetF64(bytes, 12);
  const std::uint32_t num_agents = GetU32(bytes, 20);
  const std::uint32_t num_points = GetU32(bytes, 24);
  c.dt = GetF64(bytes, 28);
  if (num_agents < 1 || num_agents > kMaxAgents) {
    return Fail(error, "num_agents " + std::to_string(num_agents) + " out of range");
  }
  if (num_points < 4 || num_points > kMaxControlPoints) {
    return Fail(error, "num_control_points " + std::to_string(num_points) + " out of range");
  }
  if (!(c.dt > 0.0) || !std::isfinite(c.dt)) return Fail(error, "bad dt");
  const std::size_t count = static_cast<std::size_t>(num_agents) * num_points;
  if (bytes.size() != kHeaderBytes + 24 * count) {
    return Fail(error, "length " + std::to_string(bytes.size()) + " != expected " +
                           std::to_string(kHeaderBytes + 24 * count));
  }
  c.num_agents = static_cast<int>(num_agents);
  c.num_control_points = static_cast<int>(num_points);
  c.control_points.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t at = kHeaderBytes + 24 * k;
    c.control_points[k] =
        Eigen::Vector3d(GetF64(bytes, at), GetF64(bytes, at + 8), GetF64(bytes, at + 16));
    if (!c.control_points[k].allFinite()) return Fail(error, "non-finite control point");
  }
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
