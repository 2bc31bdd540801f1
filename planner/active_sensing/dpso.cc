#include "planner/active_sensing/dpso.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/angles.h"
#include "common/check.h"
#include "planner/active_sensing/dpso_message.h"

namespace canopy::planner::active_sensing {

void DpsoParams::Validate() const {
  CANOPY_REQUIRE(num_particles >= 1, "num_particles must be >= 1, got " << num_particles);
  CANOPY_REQUIRE(num_iterations >= 1, "num_iterations must be >= 1, got " << num_iterations);
  CANOPY_REQUIRE(std::isfinite(inertia) && inertia >= 0.0 && inertia < 1.0,
                 "inertia must be in [0, 1), got " << inertia);
  CANOPY_REQUIRE(std::isfinite(cognitive) && cognitive >= 0.0,
                 "cognitive must be >= 0, got " << cognitive);
  CANOPY_REQUIRE(std::isfinite(social) && social >= 0.0, "social must be >= 0, got " << social);
  CANOPY_REQUIRE(
      std::isfinite(max_velocity) && max_velocity > 0.0 && max_velocity <= std::numbers::pi,
      "max_velocity must be in (0, pi] rad, got " << max_velocity);
  CANOPY_REQUIRE(broadcast_every >= 1, "broadcast_every must be >= 1, got " << broadcast_every);
  CANOPY_REQUIRE(consensus_rounds >= 0, "consensus_rounds must be >= 0, got " << consensus_rounds);
  CANOPY_REQUIRE(
      yaw_encoding == DpsoYawEncoding::kFloat64 || yaw_encoding == DpsoYawEncoding::kFloat32,
      "yaw_encoding must be kFloat64 or kFloat32, got " << static_cast<int>(yaw_encoding));
}

bool IsBetter(const DpsoCandidate& a, const DpsoCandidate& b) {
  if (a.cost != b.cost) return a.cost < b.cost;
  return a.origin < b.origin;
}

DpsoAgent::DpsoAgent(int agent_id, const DpsoParams& params)
    : agent_id_(agent_id), params_(params) {
  CANOPY_REQUIRE(agent_id >= 0, "agent_id must be >= 0, got " << agent_id);
  params_.Validate();
}

bool DpsoAgent::Project(int d, double* angle) const {
  if (bounds_ == nullptr) return false;
  const std::size_t ud = static_cast<std::size_t>(d);
  const double w = bounds_->half_width[ud];
  if (w >= std::numbers::pi) return false;
  const double offset = WrapAngle(*angle - bounds_->centre[ud]);
  if (std::abs(offset) <= w) return false;
  *angle = WrapAngle(bounds_->centre[ud] + std::copysign(w, offset));
  return true;
}

void DpsoAgent::Initialise(const DpsoObjective& problem, Rng& rng, std::span<const double> seed,
                           const DpsoBounds* bounds) {
  const int n = problem.dimension();
  CANOPY_REQUIRE(n >= 1, "problem dimension must be >= 1, got " << n);
  CANOPY_REQUIRE(seed.empty() || static_cast<int>(seed.size()) == n,
                 "seed size " << seed.size() << " != dimension " << n);
  for (std::size_t d = 0; d < seed.size(); ++d) {
    CANOPY_REQUIRE(std::isfinite(seed[d]), "seed[" << d << "] is not finite");
  }
  if (bounds != nullptr) {
    CANOPY_REQUIRE(static_cast<int>(bounds->centre.size()) == n &&
                       static_cast<int>(bounds->half_width.size()) == n,
                   "bounds sizes " << bounds->centre.size() << ", " << bounds->half_width.size()
                                   << " != dimension " << n);
    for (int d = 0; d < n; ++d) {
      const std::size_t ud = static_cast<std::size_t>(d);
      CANOPY_REQUIRE(std::isfinite(bounds->centre[ud]), "bounds centre " << d << " not finite");
      CANOPY_REQUIRE(bounds->half_width[ud] > 0.0,
                     "bounds half_width " << d << " must be > 0, got " << bounds->half_width[ud]);
    }
  }
  bounds_ = bounds;
  problem_ = &problem;
  dimension_ = n;
  rng_ = Rng(rng.NextU64());
  iteration_ = 0;
  num_evaluations_ = 0;
  const std::size_t size = static_cast<std::size_t>(params_.num_particles) * n;
  position_.resize(size);
  velocity_.resize(size);
  // Alg. 1 line 1: random positions and velocities.
  for (std::size_t k = 0; k < size; ++k) {
    position_[k] = rng_.Uniform(-std::numbers::pi, std::numbers::pi);
    velocity_[k] = rng_.Uniform(-params_.max_velocity, params_.max_velocity);
  }
  if (bounds_ != nullptr) {
    // The same draws, scaled from [-pi, pi) into each bounded angle's interval.
    for (std::size_t k = 0; k < size; ++k) {
      const std::size_t d = k % static_cast<std::size_t>(n);
      const double w = bounds_->half_width[d];
      if (w < std::numbers::pi) {
        position_[k] = WrapAngle(bounds_->centre[d] + position_[k] * (w / std::numbers::pi));
      }
    }
  }
  for (std::size_t d = 0; d < seed.size(); ++d) {
    position_[d] = WrapAngle(seed[d]);
    Project(static_cast<int>(d), &position_[d]);
  }
  best_position_ = position_;
  best_cost_.assign(static_cast<std::size_t>(params_.num_particles),
                    std::numeric_limits<double>::infinity());
  group_best_ = DpsoCandidate{};
  group_best_.theta.assign(static_cast<std::size_t>(n), 0.0);
}

void DpsoAgent::Iterate() {
  if (problem_ == nullptr) throw std::logic_error("DpsoAgent::Iterate: call Initialise first");
  if (iteration_ >= params_.num_iterations) {
    throw std::logic_error("DpsoAgent::Iterate: all num_iterations iterations are done");
  }
  const int n = dimension_;
  const std::size_t un = static_cast<std::size_t>(n);
  // Alg. 1 lines 3-8: evaluate, update the particle bests and the group best.
  for (int p = 0; p < params_.num_particles; ++p) {
    const std::span<const double> x(&position_[static_cast<std::size_t>(p) * un], un);
    const double cost = problem_->Evaluate(x);
    CANOPY_CHECK_MSG(!std::isnan(cost), "objective returned NaN");
    ++num_evaluations_;
    if (cost < best_cost_[static_cast<std::size_t>(p)]) {
      best_cost_[static_cast<std::size_t>(p)] = cost;
      std::copy(x.begin(), x.end(), best_position_.begin() + static_cast<std::ptrdiff_t>(p * un));
      DpsoCandidate candidate{std::vector<double>(x.begin(), x.end()), cost, agent_id_};
      if (IsBetter(candidate, group_best_)) group_best_ = std::move(candidate);
    }
  }
  // Line 9: inertia-weight velocity and position update on the torus.
  for (int p = 0; p < params_.num_particles; ++p) {
    for (int d = 0; d < n; ++d) {
      const std::size_t k = static_cast<std::size_t>(p) * un + static_cast<std::size_t>(d);
      const double r1 = rng_.Uniform();
      const double r2 = rng_.Uniform();
      double v = params_.inertia * velocity_[k] +
                 params_.cognitive * r1 * WrapAngle(best_position_[k] - position_[k]) +
                 params_.social * r2 *
                     WrapAngle(group_best_.theta[static_cast<std::size_t>(d)] - position_[k]);
      v = std::clamp(v, -params_.max_velocity, params_.max_velocity);
      velocity_[k] = v;
      position_[k] = WrapAngle(position_[k] + v);
      if (Project(d, &position_[k])) velocity_[k] = 0.0;
    }
  }
  ++iteration_;
}

bool DpsoAgent::OfferBest(const DpsoCandidate& received) {
  CANOPY_REQUIRE(problem_ != nullptr, "call Initialise first");
  CANOPY_REQUIRE(static_cast<int>(received.theta.size()) == dimension_,
                 "received theta size " << received.theta.size() << " != dimension " << dimension_);
  CANOPY_REQUIRE(!std::isnan(received.cost), "received cost is NaN");
  if (!IsBetter(received, group_best_)) return false;
  group_best_ = received;
  return true;
}

bool DpsoAgent::ShouldBroadcast(int iteration) const {
  return (iteration + 1) % params_.broadcast_every == 0 || iteration + 1 == params_.num_iterations;
}

namespace {

struct Outgoing {
  int from = 0;
  std::vector<std::uint8_t> bytes;
};

// Serializes every broadcasting agent's best, then delivers (two phases, so that a round is
// synchronous: what an agent sends does not depend on what it receives in the same step).
void Exchange(std::vector<DpsoAgent>& agents, const std::vector<bool>& broadcasting,
              std::uint64_t plan_id, int k_index, int step, DpsoYawEncoding encoding,
              const DpsoDeliveryFn& delivered, DpsoRoundResult* result) {
  std::vector<Outgoing> outgoing;
  for (std::size_t a = 0; a < agents.size(); ++a) {
    if (!broadcasting[a]) continue;
    const DpsoCandidate& best = agents[a].GroupBest();
    if (!std::isfinite(best.cost)) continue;
    DpsoBestMessage message{static_cast<int>(a), best.origin, plan_id, k_index,
                            best.cost,           best.theta};
    outgoing.push_back({static_cast<int>(a), SerializeDpsoBest(message, encoding)});
  }
  for (const Outgoing& out : outgoing) {
    for (std::size_t to = 0; to < agents.size(); ++to) {
      if (static_cast<int>(to) == out.from) continue;
      ++result->messages_sent;
      result->bytes_sent += static_cast<std::int64_t>(out.bytes.size());
      if (!delivered(out.from, static_cast<int>(to), step)) continue;
      ++result->messages_delivered;
      const wire::Parsed<DpsoBestMessage> parsed = ParseDpsoBest(out.bytes);
      CANOPY_CHECK_MSG(parsed.ok(), parsed.error().message);
      if (parsed->plan_id != plan_id || parsed->k_index != k_index) continue;
      agents[to].OfferBest(DpsoCandidate{parsed->theta, parsed->cost, parsed->origin});
    }
  }
}

bool AllAgree(const std::vector<DpsoAgent>& agents) {
  for (const DpsoAgent& agent : agents) {
    const DpsoCandidate& a = agent.GroupBest();
    const DpsoCandidate& b = agents.front().GroupBest();
    // A candidate is identified by its origin and cost (its theta may be float32-rounded).
    if (a.cost != b.cost || a.origin != b.origin) return false;
  }
  return true;
}

}  // namespace

DpsoRoundResult RunDpsoRound(std::span<const DpsoObjective* const> problems,
                             const DpsoParams& params, std::uint64_t plan_id, int k_index, Rng& rng,
                             const DpsoDeliveryFn& delivered, std::span<const double> start,
                             const DpsoBounds* bounds) {
  params.Validate();
  CANOPY_REQUIRE(!problems.empty(), "problems must hold at least one agent");
  CANOPY_REQUIRE(problems.size() <= 65535, "at most 65535 agents, got " << problems.size());
  CANOPY_REQUIRE(static_cast<bool>(delivered), "delivered must be callable");
  const int dimension = problems.front() != nullptr ? problems.front()->dimension() : 0;
  for (std::size_t a = 0; a < problems.size(); ++a) {
    CANOPY_REQUIRE(problems[a] != nullptr, "problems[" << a << "] is null");
    CANOPY_REQUIRE(problems[a]->dimension() == dimension, "problems[" << a << "] dimension "
                                                                      << problems[a]->dimension()
                                                                      << " != " << dimension);
  }
  const std::uint64_t seed = rng.NextU64();
  std::vector<DpsoAgent> agents;
  agents.reserve(problems.size());
  for (std::size_t a = 0; a < problems.size(); ++a) {
    agents.emplace_back(static_cast<int>(a), params);
    Rng agent_rng = Rng::ForStream(seed, a);
    agents.back().Initialise(*problems[a], agent_rng,
                             params.warm_start ? start : std::span<const double>{}, bounds);
  }
  DpsoRoundResult result;
  std::vector<bool> broadcasting(agents.size());
  for (int it = 0; it < params.num_iterations; ++it) {
    for (std::size_t a = 0; a < agents.size(); ++a) {
      agents[a].Iterate();
      broadcasting[a] = agents[a].ShouldBroadcast(it);
    }
    Exchange(agents, broadcasting, plan_id, k_index, it, params.yaw_encoding, delivered, &result);
  }
  // Final consensus: flood the held bests; stop early once all agree (later rounds would change
  // nothing, as no candidate beats the one everybody holds).
  std::fill(broadcasting.begin(), broadcasting.end(), true);
  for (int r = 0; r < params.consensus_rounds && !AllAgree(agents); ++r) {
    Exchange(agents, broadcasting, plan_id, k_index, params.num_iterations + r, params.yaw_encoding,
             delivered, &result);
    ++result.consensus_rounds_used;
  }
  for (const DpsoAgent& agent : agents) {
    DpsoCandidate best = agent.GroupBest();
    if (params.yaw_encoding == DpsoYawEncoding::kFloat32) {
      // Receivers hold float32-rounded yaws; round the origin's copy the same way.
      for (double& y : best.theta) y = static_cast<double>(static_cast<float>(y));
    }
    result.final_best.push_back(std::move(best));
    result.num_evaluations += agent.num_evaluations();
  }
  result.consensus = true;
  for (const DpsoCandidate& c : result.final_best) {
    if (c.theta != result.final_best.front().theta) result.consensus = false;
  }
  return result;
}

}  // namespace canopy::planner::active_sensing
