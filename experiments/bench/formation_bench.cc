// BM_FormationPlan/N: one UAV's STGO solve (front end, fit, L-BFGS on Eq. (6) for all N agents)
// in the default forest (N = 16: the 60-tree forest of forest_grid16, the scenario of that size),
// on a 20 x 20 x 3 m local map stored as a 0.1 m voxel distance grid queried trilinearly (as the
// mapping ESDF is), from states recorded along a forest crossing.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "common/random.h"
#include "planner/formation/formation_planner.h"
#include "test_support/world_distance_field.h"
#include "world_gen/generators.h"

namespace canopy::planner::formation {
namespace {

struct BenchScene {
  std::vector<testing::GridDistanceField> maps;
  std::vector<std::vector<AgentStartState>> starts;
  Eigen::Vector3d goal_W;
};

// Realistic planning states: a receding-horizon crossing of `forest` (seed 1) on the
// analytic field, 1 s per step; every third step's states become a scene with its own local map
// (20 x 20 x 3 m around the formation centre, 0.1 m voxels).
BenchScene MakeScene(const Formation& formation, const world_gen::ForestParams& forest) {
  const world_gen::GeneratedWorld g = world_gen::GenerateForest(forest, 1);
  BenchScene scene;
  scene.goal_W = g.goal_W;
  FormationPlannerParams params;
  params.lbfgs.max_time_s = 10.0;
  canopy::Rng rng(1);
  std::vector<AgentStartState> states;
  for (const Eigen::Vector3d& p : PlaceFormation(formation, g.start_W, 0.0, 1.0)) {
    AgentStartState a;
    a.p_W = p;
    states.push_back(a);
  }
  const double n = formation.num_agents();
  for (int step = 0; step < 60 && scene.maps.size() < 12; ++step) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const AgentStartState& s : states) c += s.p_W / n;
    if ((c - g.goal_W).norm() < 1.0) break;
    const testing::WorldDistanceField local = testing::WorldDistanceField::Around(g.world, c, 10.0);
    if (step % 3 == 1) {
      scene.maps.emplace_back(local, 0.1);
      scene.starts.push_back(states);
    }
    FormationPlanRequest req{&local, states, g.goal_W, formation, 0, 0.0, {}};
    const FormationPlan plan = PlanFormation(req, params, &rng);
    if (plan.trajectories.empty()) break;
    const double t = std::min(1.0, plan.trajectories[0].duration());
    for (size_t i = 0; i < states.size(); ++i) {
      states[i].p_W = plan.trajectories[i].Position(t);
      states[i].v_W = plan.trajectories[i].Velocity(t);
      states[i].a_W = plan.trajectories[i].Acceleration(t);
    }
  }
  return scene;
}

void BM_FormationPlan(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Formation formation = n == 4 ? Diamond() : n == 6 ? Rectangle() : Grid(4, n / 4);
  world_gen::ForestParams forest;
  if (n == 16) forest.num_trees = 60;
  const BenchScene scene = MakeScene(formation, forest);
  if (scene.maps.empty()) {
    state.SkipWithError("no planning states recorded");
    return;
  }
  FormationPlannerParams params;
  canopy::Rng rng(7);
  size_t k = 0;
  double total_ms = 0.0;
  int ok = 0;
  int runs = 0;
  int evaluations = 0;
  for (auto _ : state) {
    const size_t i = k++ % scene.maps.size();
    FormationPlanRequest req{&scene.maps[i], scene.starts[i], scene.goal_W, formation, 0, 0.0, {}};
    const auto t0 = std::chrono::steady_clock::now();
    const FormationPlan plan = PlanFormation(req, params, &rng);
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(plan.cost);
    ok += plan.status == PlanStatus::kOk ? 1 : 0;
    evaluations += plan.num_evaluations;
    ++runs;
  }
  state.counters["ms"] = total_ms / runs;
  state.counters["ok_rate"] = static_cast<double>(ok) / runs;
  state.counters["evaluations"] = static_cast<double>(evaluations) / runs;
  state.counters["scenes"] = static_cast<double>(scene.maps.size());
}

BENCHMARK(BM_FormationPlan)->Arg(4)->Arg(6)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace canopy::planner::formation
