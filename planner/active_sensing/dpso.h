#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "common/random.h"

namespace canopy::planner::active_sensing {

/// A cost over angles Theta in [-pi, pi)^n, minimised by DPSO. Evaluate must be a pure function
/// of Theta (the same Theta gives the same value).
class DpsoObjective {
 public:
  virtual ~DpsoObjective() = default;
  /// Number of angles n, >= 1.
  virtual int dimension() const = 0;
  /// Cost at Theta (rad, size dimension()), finite.
  virtual double Evaluate(std::span<const double> theta) const = 0;
};

/// How the yaws of a broadcast best travel (SerializeDpsoBest).
enum class DpsoYawEncoding : std::uint8_t {
  kFloat64 = 0,  ///< 8 bytes per yaw: receivers hold exactly the sender's Theta.
  kFloat32 = 1,  ///< 4 bytes per yaw: RunDpsoRound then rounds every final Theta to float32.
};

/// Parameters of DPSO (Alg. 1, Peng et al.): inertia-weight PSO on the torus [-pi, pi)^n.
struct DpsoParams {
  int num_particles = 40;     ///< Particles per UAV's group, >= 1 (paper: 40).
  int num_iterations = 20;    ///< Iterations of Alg. 1, >= 1 (paper: 20).
  double inertia = 0.7;       ///< Inertia weight w in v <- w v + ..., [0, 1).
  double cognitive = 1.5;     ///< c1, pull to the particle's own best, >= 0.
  double social = 1.5;        ///< c2, pull to the group best, >= 0.
  double max_velocity = 1.0;  ///< Per-angle velocity clamp, rad per iteration, (0, pi].
  int broadcast_every = 5;    ///< Broadcast the group best every this many iterations, >= 1
                              ///< (every 5th: a fifth of the exchange, the same consensus).
  /// Flooding rounds after the last iteration in RunDpsoRound, >= 0: every UAV rebroadcasts the
  /// best it holds, and a received better one replaces it. All UAVs end with the same Theta when
  /// the overall best reaches each of them along delivered links within this many rounds (N - 1
  /// rounds when every round's delivered links form a strongly connected graph).
  int consensus_rounds = 10;
  DpsoYawEncoding yaw_encoding = DpsoYawEncoding::kFloat32;  ///< Broadcast precision.
  /// Start every group's first particle at the seed RunDpsoRound is given (the yaw planner's
  /// Theta_{k-1}) instead of a random draw, so that a round whose optimum has several near-equal
  /// basins keeps the one the swarm flies unless another is strictly better (false: Alg. 1's
  /// random start for all particles; the draws are the same either way).
  bool warm_start = true;
  void Validate() const;  ///< Throws std::invalid_argument naming the bad field.
};

/// Where each angle may lie: within half_width[d] of centre[d] on the circle (rad; a half width
/// of pi or more leaves the angle free). Both of size n, centre finite, half_width > 0.
struct DpsoBounds {
  std::vector<double> centre;
  std::vector<double> half_width;
};

/// A candidate Theta with the cost its origin computed. Order (IsBetter): lower cost, ties broken
/// by lower origin id, so that every UAV ranks the same candidates the same way.
struct DpsoCandidate {
  std::vector<double> theta;  ///< rad, each in [-pi, pi).
  double cost = std::numeric_limits<double>::infinity();
  int origin = -1;  ///< Id of the UAV whose particle group found it; -1 for none.
};

/// True when `a` ranks strictly before `b`: a.cost < b.cost, or equal costs and a.origin <
/// b.origin.
bool IsBetter(const DpsoCandidate& a, const DpsoCandidate& b);

/// One UAV's particle group over the whole Theta (all N UAVs' yaws), Alg. 1 of Peng et al., with
/// a step-wise API so that the caller can interleave network exchange:
///   agent.Initialise(problem, rng);
///   for (it = 0; it < params.num_iterations; ++it) {
///     agent.Iterate();                        // Alg. 1 lines 3-9
///     if (agent.ShouldBroadcast(it)) send(agent.GroupBest());
///     for (received) agent.OfferBest(received);  // lines 10-13
///   }
///   use agent.GroupBest().theta
class DpsoAgent {
 public:
  /// Throws std::invalid_argument on bad params or a negative id.
  DpsoAgent(int agent_id, const DpsoParams& params);

  /// Draws positions uniformly in [-pi, pi)^n and velocities uniformly in
  /// [-max_velocity, max_velocity]^n (Alg. 1 line 1) from a generator seeded by one draw of
  /// `rng`; clears the bests. A non-empty `seed` (size n, finite) replaces the first particle's
  /// position (wrapped), the draws staying the same. With `bounds`, each bounded angle's draw is
  /// scaled into its interval, the seed projected onto it, and every move that would leave it stops
  /// at its edge with that velocity zeroed. `problem` and `bounds` must outlive the agent's use.
  void Initialise(const DpsoObjective& problem, Rng& rng, std::span<const double> seed = {},
                  const DpsoBounds* bounds = nullptr);
  /// One iteration: evaluate every particle, update its best and the group best (Alg. 1 lines
  /// 3-8), then move every particle (line 9): v <- w v + c1 r1 wrap(pbest - x) +
  /// c2 r2 wrap(gbest - x), clamped to max_velocity; x <- wrap(x + v). r1, r2 uniform per angle.
  /// Throws std::logic_error before Initialise or after num_iterations iterations.
  void Iterate();
  /// The best candidate this agent holds (its own or a received one); cost +inf before the first
  /// Iterate.
  const DpsoCandidate& GroupBest() const { return group_best_; }
  /// Alg. 1 lines 10-13: a received candidate that IsBetter than the held one replaces it, and
  /// the particles are pulled to it from the next Iterate. Returns true when it replaced.
  /// Throws std::invalid_argument when its size differs from the problem's dimension or its cost
  /// is NaN.
  bool OfferBest(const DpsoCandidate& received);
  /// True when the group best is to be broadcast after iteration `iteration` (0-based):
  /// (iteration + 1) % broadcast_every == 0, and always after the last iteration.
  bool ShouldBroadcast(int iteration) const;
  /// Iterations done since Initialise.
  int iteration() const { return iteration_; }
  int agent_id() const { return agent_id_; }
  /// Particle positions, [particle * dimension + angle], rad, for inspection and plots.
  const std::vector<double>& positions() const { return position_; }
  /// Number of cost evaluations since Initialise.
  std::int64_t num_evaluations() const { return num_evaluations_; }

 private:
  int agent_id_;
  DpsoParams params_;
  const DpsoObjective* problem_ = nullptr;
  Rng rng_{0};
  int dimension_ = 0;
  int iteration_ = 0;
  std::int64_t num_evaluations_ = 0;
  std::vector<double> position_;       // [particle * n + angle]
  std::vector<double> velocity_;       // same layout
  std::vector<double> best_position_;  // same layout
  std::vector<double> best_cost_;      // [particle]
  const DpsoBounds* bounds_ = nullptr;
  // Angle d within its bounds (unchanged when free); true when it was moved.
  bool Project(int d, double* angle) const;
  DpsoCandidate group_best_;
};

/// Whether a message from `from` to `to` sent in exchange step `step` arrives. Steps
/// 0..num_iterations-1 are the iterations, num_iterations + r the r-th consensus round.
using DpsoDeliveryFn = std::function<bool(int from, int to, int step)>;

/// Outcome of RunDpsoRound.
struct DpsoRoundResult {
  std::vector<DpsoCandidate> final_best;  ///< Per agent, what it ends with.
  bool consensus = false;                 ///< All agents hold the same Theta (bit-identical).
  int consensus_rounds_used = 0;          ///< Flooding rounds run (stops once all agree).
  std::int64_t messages_sent = 0;         ///< Broadcasts x receivers addressed.
  std::int64_t messages_delivered = 0;
  std::int64_t bytes_sent = 0;       ///< Serialized bytes per broadcast x receivers addressed.
  std::int64_t num_evaluations = 0;  ///< Cost evaluations, all agents.
};

/// Drives M = problems.size() agents through Alg. 1 with broadcasts every broadcast_every
/// iterations, each message serialized (SerializeDpsoBest) and parsed on delivery; after the
/// last iteration every agent takes the best it holds, then up to consensus_rounds flooding
/// rounds spread the best (ties: lowest origin id). problems[a] is agent a's view of the problem
/// (the same object for all in a shared map). Agent a's generator: Rng::ForStream(seed, a), seed
/// one draw of `rng`. With params.warm_start, every agent's first particle starts at `start`
/// (size: the dimension) when it is not empty; with `bounds` every agent searches within them
/// (see DpsoAgent::Initialise). For tests, the benchmark and a simulator that exchanges
/// synchronously.
DpsoRoundResult RunDpsoRound(std::span<const DpsoObjective* const> problems,
                             const DpsoParams& params, std::uint64_t plan_id, int k_index, Rng& rng,
                             const DpsoDeliveryFn& delivered, std::span<const double> start = {},
                             const DpsoBounds* bounds = nullptr);

}  // namespace canopy::planner::active_sensing
