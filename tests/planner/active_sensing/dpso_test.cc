#include "planner/active_sensing/dpso.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/angles.h"
#include "common/random.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kPi = std::numbers::pi;

// Rastrigin-like on the torus: sum_d (1 - cos(x_d - a_d)) + A (1 - cos(5 (x_d - a_d))). The
// global minimum 0 is at x = a; every coordinate has four more local minima near a + 2 pi j / 5.
class TorusRastrigin final : public DpsoObjective {
 public:
  TorusRastrigin(std::vector<double> minimum, double ripple)
      : minimum_(std::move(minimum)), ripple_(ripple) {}
  int dimension() const override { return static_cast<int>(minimum_.size()); }
  double Evaluate(std::span<const double> x) const override {
    double f = 0.0;
    for (std::size_t d = 0; d < minimum_.size(); ++d) {
      const double e = x[d] - minimum_[d];
      f += (1.0 - std::cos(e)) + ripple_ * (1.0 - std::cos(5.0 * e));
    }
    return f;
  }

 private:
  std::vector<double> minimum_;
  double ripple_;
};

// Deterministic i.i.d. loss per (from, to, step).
DpsoDeliveryFn Lossy(double loss, std::uint64_t seed) {
  return [loss, seed](int from, int to, int step) {
    const std::uint64_t key =
        Rng::SplitMix64(seed ^ Rng::SplitMix64(static_cast<std::uint64_t>(from) * 1000003ULL +
                                               static_cast<std::uint64_t>(to) * 7919ULL +
                                               static_cast<std::uint64_t>(step) * 104729ULL));
    return static_cast<double>(key >> 11) * 0x1.0p-53 >= loss;
  };
}

TEST(DpsoTest, ParamsValidate) {
  DpsoParams p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_EQ(p.num_particles, 40);
  EXPECT_EQ(p.num_iterations, 20);
  p.inertia = 1.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = DpsoParams{};
  p.max_velocity = 0.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = DpsoParams{};
  p.broadcast_every = 0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  EXPECT_THROW(DpsoAgent(-1, DpsoParams{}), std::invalid_argument);
}

TEST(DpsoTest, CandidateOrderBreaksTiesByLowestOrigin) {
  const DpsoCandidate a{{0.0}, 1.0, 2};
  const DpsoCandidate b{{0.5}, 1.0, 1};
  const DpsoCandidate c{{0.5}, 0.5, 3};
  EXPECT_TRUE(IsBetter(b, a));
  EXPECT_FALSE(IsBetter(a, b));
  EXPECT_TRUE(IsBetter(c, b));
  EXPECT_FALSE(IsBetter(a, a));
}

TEST(DpsoTest, FindsTheGlobalMinimumOfAMultimodalTorusFunction) {
  // Minimum with coordinates next to the +-pi seam.
  const TorusRastrigin f({kPi - 0.03, -kPi + 0.02, 1.0, -2.0}, 0.5);
  const std::vector<const DpsoObjective*> problems(4, &f);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Rng rng(seed);
    const DpsoRoundResult r =
        RunDpsoRound(problems, DpsoParams{}, 1, 0, rng, [](int, int, int) { return true; });
    ASSERT_TRUE(r.consensus);
    const DpsoCandidate& best = r.final_best.front();
    EXPECT_LT(best.cost, 0.02) << "seed " << seed;
    EXPECT_NEAR(WrapAngle(best.theta[0] - (kPi - 0.03)), 0.0, 0.08);
    EXPECT_NEAR(WrapAngle(best.theta[1] - (-kPi + 0.02)), 0.0, 0.08);
    EXPECT_NEAR(best.theta[2], 1.0, 0.08);
    EXPECT_NEAR(best.theta[3], -2.0, 0.08);
    for (double y : best.theta) {
      EXPECT_GE(y, -kPi);
      EXPECT_LT(y, kPi);
    }
    EXPECT_EQ(r.num_evaluations, 4 * 40 * 20);
  }
}

TEST(DpsoTest, ParticlesMoveAcrossTheSeamAlongTheShortestPath) {
  // Pure social pull (no inertia, no own best): each particle moves toward the group best by a
  // fraction of the wrapped difference, so its distance on the circle cannot grow. A plain
  // difference would send particles at -pi + e towards a best at pi - e through 0.
  const TorusRastrigin f({kPi - 0.6}, 0.0);
  DpsoParams params;
  params.num_particles = 200;
  params.inertia = 0.0;
  params.cognitive = 0.0;
  params.social = 1.0;
  params.max_velocity = kPi;
  DpsoAgent agent(0, params);
  Rng rng(9);
  agent.Initialise(f, rng);
  const std::vector<double> before = agent.positions();
  agent.Iterate();
  const double best = agent.GroupBest().theta[0];
  const std::vector<double>& after = agent.positions();
  int crossed = 0;
  for (std::size_t p = 0; p < before.size(); ++p) {
    const double d_before = std::abs(WrapAngle(before[p] - best));
    const double d_after = std::abs(WrapAngle(after[p] - best));
    EXPECT_LE(d_after, d_before + 1e-12) << "particle " << p;
    EXPECT_GE(after[p], -kPi);
    EXPECT_LT(after[p], kPi);
    if ((before[p] < 0.0) != (after[p] < 0.0) && std::abs(before[p]) > kPi / 2) ++crossed;
  }
  EXPECT_GT(crossed, 10);  // Many particles did cross the +-pi seam.
}

TEST(DpsoTest, OfferBestReplacesOnlyWhenBetter) {
  const TorusRastrigin f({0.0, 0.0}, 0.1);
  DpsoAgent agent(2, DpsoParams{});
  Rng rng(4);
  agent.Initialise(f, rng);
  EXPECT_THROW(agent.OfferBest(DpsoCandidate{{0.0}, 0.0, 1}), std::invalid_argument);
  agent.Iterate();
  const double own = agent.GroupBest().cost;
  EXPECT_FALSE(agent.OfferBest(DpsoCandidate{{1.0, 1.0}, own + 1.0, 0}));
  EXPECT_EQ(agent.GroupBest().origin, 2);
  EXPECT_TRUE(agent.OfferBest(DpsoCandidate{{0.0, 0.0}, 0.0, 3}));
  EXPECT_EQ(agent.GroupBest().origin, 3);
  // Equal cost, lower origin wins; higher does not.
  EXPECT_FALSE(agent.OfferBest(DpsoCandidate{{0.1, 0.0}, 0.0, 4}));
  EXPECT_TRUE(agent.OfferBest(DpsoCandidate{{0.1, 0.0}, 0.0, 1}));
  EXPECT_EQ(agent.GroupBest().origin, 1);
  // The received best pulls the particles: the group best stays at least that good.
  for (int it = 1; it < 20; ++it) agent.Iterate();
  EXPECT_LE(agent.GroupBest().cost, 0.0);
  EXPECT_THROW(agent.Iterate(), std::logic_error);
}

TEST(DpsoTest, ShouldBroadcastEveryNAndAfterTheLast) {
  DpsoParams params;
  params.broadcast_every = 3;
  params.num_iterations = 7;
  const DpsoAgent agent(0, params);
  std::vector<int> sent;
  for (int it = 0; it < 7; ++it) {
    if (agent.ShouldBroadcast(it)) sent.push_back(it);
  }
  EXPECT_EQ(sent, (std::vector<int>{2, 5, 6}));
}

TEST(DpsoTest, EveryAgentHoldsTheSameThetaUnderMessageLoss) {
  const TorusRastrigin f({0.3, -1.2, 2.9, -3.0}, 0.5);
  const std::vector<const DpsoObjective*> problems(4, &f);
  DpsoParams params;
  params.broadcast_every = 2;
  for (double loss : {0.0, 0.3, 0.5, 0.7}) {
    for (std::uint64_t seed = 0; seed < 8; ++seed) {
      Rng rng(100 + seed);
      const DpsoRoundResult r = RunDpsoRound(problems, params, 7, 2, rng, Lossy(loss, seed));
      EXPECT_TRUE(r.consensus) << "loss " << loss << " seed " << seed;
      // What they agree on is the best any agent held.
      for (const DpsoCandidate& c : r.final_best) {
        EXPECT_EQ(c.theta, r.final_best.front().theta);
        EXPECT_EQ(c.cost, r.final_best.front().cost);
      }
      if (loss > 0.0) {
        EXPECT_LT(r.messages_delivered, r.messages_sent);
      }
    }
  }
}

TEST(DpsoTest, ConsensusOverASingleDeliveryPathAndItsFailureWithout) {
  const TorusRastrigin f({0.3, -1.2, 2.9}, 0.5);
  const std::vector<const DpsoObjective*> problems(5, &f);
  DpsoParams params;
  params.consensus_rounds = 4;  // N - 1.
  // Only i -> i + 1 (a ring) ever delivers: one path to every agent.
  const auto ring = [](int from, int to, int) { return to == (from + 1) % 5; };
  Rng rng(21);
  const DpsoRoundResult r = RunDpsoRound(problems, params, 1, 0, rng, ring);
  EXPECT_TRUE(r.consensus);
  // With every message lost the agents keep their own bests, which differ.
  Rng rng2(21);
  const DpsoRoundResult none =
      RunDpsoRound(problems, params, 1, 0, rng2, [](int, int, int) { return false; });
  EXPECT_FALSE(none.consensus);
  EXPECT_EQ(none.messages_delivered, 0);
  EXPECT_EQ(none.consensus_rounds_used, 4);
  for (std::size_t a = 0; a < none.final_best.size(); ++a) {
    EXPECT_EQ(none.final_best[a].origin, static_cast<int>(a));
  }
  // The lossless result is at least as good as any isolated agent's.
  for (const DpsoCandidate& c : none.final_best) EXPECT_LE(r.final_best[0].cost, c.cost + 1e-12);
}

TEST(DpsoTest, Float32BroadcastStillAgrees) {
  const TorusRastrigin f({0.3, -1.2, 2.9, -3.1}, 0.5);
  const std::vector<const DpsoObjective*> problems(4, &f);
  DpsoParams params;
  params.yaw_encoding = DpsoYawEncoding::kFloat32;
  Rng rng(3);
  const DpsoRoundResult r = RunDpsoRound(problems, params, 1, 0, rng, Lossy(0.4, 5));
  EXPECT_TRUE(r.consensus);
  Rng rng64(3);
  params.yaw_encoding = DpsoYawEncoding::kFloat64;
  const DpsoRoundResult r64 = RunDpsoRound(problems, params, 1, 0, rng64, Lossy(0.4, 5));
  EXPECT_LT(r.bytes_sent, r64.bytes_sent);
}

TEST(DpsoTest, SameSeedSameResultDifferentSeedDifferent) {
  const TorusRastrigin f({0.3, -1.2, 2.9, -3.1}, 0.5);
  const std::vector<const DpsoObjective*> problems(4, &f);
  Rng a(42);
  Rng b(42);
  Rng c(43);
  const auto lossy = Lossy(0.3, 1);
  const DpsoRoundResult ra = RunDpsoRound(problems, DpsoParams{}, 1, 0, a, lossy);
  const DpsoRoundResult rb = RunDpsoRound(problems, DpsoParams{}, 1, 0, b, lossy);
  const DpsoRoundResult rc = RunDpsoRound(problems, DpsoParams{}, 1, 0, c, lossy);
  EXPECT_EQ(ra.final_best.front().theta, rb.final_best.front().theta);
  EXPECT_EQ(ra.final_best.front().cost, rb.final_best.front().cost);
  EXPECT_EQ(ra.bytes_sent, rb.bytes_sent);
  EXPECT_NE(ra.final_best.front().theta, rc.final_best.front().theta);
}

TEST(DpsoTest, BoundedAnglesStayWithinReachAndEndAtTheNearestEdge) {
  // The unbounded minimum (0.3, -1.2, -2.5) lies outside the intervals of the first and the
  // third angle (the third's, [2.7, 3.3], across the seam); the second angle is free.
  const TorusRastrigin f({0.3, -1.2, -2.5}, 0.0);
  const DpsoBounds bounds{{1.5, 0.0, 3.0}, {0.4, kPi, 0.3}};
  const std::vector<const DpsoObjective*> problems(3, &f);
  DpsoParams params;
  params.yaw_encoding = DpsoYawEncoding::kFloat64;
  DpsoAgent agent(0, params);
  Rng rng(7);
  agent.Initialise(f, rng, {}, &bounds);
  for (int it = 0; it < params.num_iterations; ++it) {
    for (std::size_t k = 0; k < agent.positions().size(); ++k) {
      const std::size_t d = k % 3;
      if (d == 1) continue;
      EXPECT_LE(std::abs(WrapAngle(agent.positions()[k] - bounds.centre[d])),
                bounds.half_width[d] + 1e-12)
          << "iteration " << it << " entry " << k;
    }
    agent.Iterate();
  }
  Rng round_rng(7);
  const DpsoRoundResult r = RunDpsoRound(
      problems, params, 1, 0, round_rng, [](int, int, int) { return true; }, {}, &bounds);
  const std::vector<double>& theta = r.final_best.front().theta;
  EXPECT_NEAR(theta[0], 1.1, 1e-3);              // The edge nearer 0.3.
  EXPECT_NEAR(theta[1], -1.2, 2e-2);             // Free: the minimum.
  EXPECT_NEAR(theta[2], 3.3 - 2.0 * kPi, 1e-3);  // The edge 3.3, past the seam.
  EXPECT_TRUE(r.consensus);
  const DpsoBounds wrong{{0.0, 0.0}, {1.0, 1.0}};
  EXPECT_THROW(agent.Initialise(f, rng, {}, &wrong), std::invalid_argument);
  const DpsoBounds flat{{0.0, 0.0, 0.0}, {1.0, 0.0, 1.0}};
  EXPECT_THROW(agent.Initialise(f, rng, {}, &flat), std::invalid_argument);
}

TEST(DpsoTest, AWarmStartNeverEndsWorseThanItsSeed) {
  // A narrow global minimum that random particles rarely find: a warm start at it keeps it.
  class Needle final : public DpsoObjective {
   public:
    int dimension() const override { return 4; }
    double Evaluate(std::span<const double> x) const override {
      double wide = 0.0;
      double narrow = 0.0;
      for (std::size_t d = 0; d < 4; ++d) {
        wide += 1.0 - std::cos(x[d] + 2.0);
        narrow += 1.0 - std::cos(x[d] - 1.0);
      }
      return std::min(wide, narrow > 0.02 ? 1e9 : narrow - 1.0);
    }
  };
  const Needle f;
  const std::vector<double> seed = {1.0, 1.0, 1.0, 1.0};
  const std::vector<const DpsoObjective*> problems(4, &f);
  int cold_found = 0;
  for (std::uint64_t s = 1; s <= 10; ++s) {
    DpsoParams params;
    params.warm_start = true;
    Rng warm_rng(s);
    const DpsoRoundResult warm = RunDpsoRound(
        problems, params, 1, 0, warm_rng, [](int, int, int) { return true; }, seed);
    EXPECT_LE(warm.final_best.front().cost, f.Evaluate(seed)) << "seed " << s;
    params.warm_start = false;
    Rng cold_rng(s);
    const DpsoRoundResult cold = RunDpsoRound(
        problems, params, 1, 0, cold_rng, [](int, int, int) { return true; }, seed);
    if (cold.final_best.front().cost < 0.0) ++cold_found;
  }
  EXPECT_LT(cold_found, 10);  // Without the seed some rounds end in the wide basin.
  DpsoAgent agent(0, DpsoParams{});
  Rng rng(1);
  EXPECT_THROW(agent.Initialise(f, rng, std::vector<double>{1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace canopy::planner::active_sensing
