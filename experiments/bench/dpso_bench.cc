// DPSO yaw planning (Sec. IV, Alg. 1, Peng et al.) on a realistic map: a 0.1 m dense occupancy
// array over a world_gen forest, trunks seen behind the formation's front at p = 0.97, seen free
// space 0.12, the rest unknown (0.5). The paper reports about 35 ms for one UAV's DPSO.

#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <memory>
#include <vector>

#include "common/random.h"
#include "planner/active_sensing/dpso.h"
#include "planner/active_sensing/perception.h"
#include "planner/active_sensing/yaw_cost.h"
#include "planner/active_sensing/yaw_plan.h"
#include "planner/mapping/map_builder.h"
#include "test_support/forest_frames.h"
#include "test_support/test_maps.h"
#include "world_gen/generators.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kResolution = 0.1;

struct Scene {
  world_gen::GeneratedWorld world;
  std::unique_ptr<testing::DenseOccupancy> map;
  std::unique_ptr<FrustumCellTable> table;
};

// The paper's forest; the formation flies +x through its middle at 1.8 m/s. Built once.
const Scene& GetScene() {
  static const Scene scene = [] {
    Scene s;
    s.world = world_gen::GenerateForest(world_gen::ForestParams{}, 1);
    s.map = std::make_unique<testing::DenseOccupancy>(
        testing::ForestMap(s.world.world, Eigen::Vector3d(-12.0, -10.0, 0.0),
                           Eigen::Vector3d(12.0, 10.0, 4.0), kResolution, /*seen_x=*/1.0));
    s.table = std::make_unique<FrustumCellTable>(CameraFrustum{}, kResolution, 360);
    return s;
  }();
  return scene;
}

// A diamond-ish formation of n UAVs around (x, 0, 1) (trees may stand close; the map does not
// care), m times 0.5 s apart; more than 4 UAVs fly in rows of 4, 1.2 m behind each other.
YawPlanRequest Request(int n, int m, const OccupancyQuery* map) {
  YawPlanRequest r;
  r.map = map;
  r.current_yaw.assign(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < m; ++k) {
    const double t = 0.5 * k;
    r.times.push_back(t);
    std::vector<Eigen::Vector3d> p;
    std::vector<Eigen::Vector3d> v;
    for (int i = 0; i < n; ++i) {
      const int row = i / 4;
      const int col = i % 4;
      p.emplace_back(-1.0 + 1.8 * t + 0.7 * (col % 2) - 1.2 * row, -2.25 + 1.5 * col, 1.0);
      v.emplace_back(1.8, 0.2 * (col - 1.5), 0.0);
    }
    r.p_W.push_back(p);
    r.v_W.push_back(v);
  }
  return r;
}

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

// This thread's CPU time, ms: what the call costs on a core of its own, whatever the load of a
// shared machine (the "ms" counters are wall time).
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// Note: benchmark::DoNotOptimize(double&) corrupts the value with GCC 12 at -O3 ("+m,r" on an
// xmm value), so results are kept alive through counters instead.

// One UAV's 40 x 20 optimisation over all n UAVs' yaws at one t_k, including building the n
// perception caches (from one EntropyColumns, as MakeYawCostProblem does; the frustum table
// depends only on the camera and is built once).
void BM_Dpso(benchmark::State& state, bool use_boost) {
  const Scene& scene = GetScene();
  const int n = static_cast<int>(state.range(0));
  const YawPlanRequest request = Request(n, 1, scene.map.get());
  YawPlannerConfig config;
  config.use_boost_overlap = use_boost;
  Rng rng(1);
  double total_ms = 0.0;
  double cpu_ms = 0.0;
  double cost = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    const YawCostProblem problem =
        MakeYawCostProblem(request, 0, request.current_yaw, config, *scene.table);
    DpsoAgent agent(0, config.dpso);
    agent.Initialise(problem, rng);
    for (int it = 0; it < config.dpso.num_iterations; ++it) agent.Iterate();
    cost = agent.GroupBest().cost;
    total_ms += Ms(std::chrono::steady_clock::now() - t0);
    cpu_ms += ThreadCpuMs() - c0;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["cost"] = cost;
}
void BM_Dpso_Clip(benchmark::State& state) { BM_Dpso(state, false); }
void BM_Dpso_Boost(benchmark::State& state) { BM_Dpso(state, true); }

// Builds the caches of `cameras` on `map` per iteration, one by one or (shared) from one
// EntropyColumns; counters ms, cpu_ms and value (the caches' bin 0 summed), and with `shared`
// cells_read.
void TimeCaches(benchmark::State& state, const OccupancyQuery& map,
                const std::vector<Eigen::Vector3d>& cameras, bool shared = false) {
  const Scene& scene = GetScene();
  double total_ms = 0.0;
  double cpu_ms = 0.0;
  double value = 0.0;
  double cells = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    if (shared) {
      const EntropyColumns columns(*scene.table, map, cameras);
      for (const Eigen::Vector3d& p : cameras) value += columns.Cache(p).BinValue(0);
      cells = static_cast<double>(columns.num_cells());
    } else {
      for (const Eigen::Vector3d& p : cameras) {
        value += BuildPerceptionCache(*scene.table, map, p).BinValue(0);
      }
    }
    total_ms += Ms(std::chrono::steady_clock::now() - t0);
    cpu_ms += ThreadCpuMs() - c0;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["value"] = value / static_cast<double>(state.iterations());
  if (shared) state.counters["cells_read"] = cells;
}

// The perception caches alone (n UAVs at one t_k).
void BM_Dpso_PerceptionCache(benchmark::State& state) {
  const Scene& scene = GetScene();
  const int n = static_cast<int>(state.range(0));
  const YawPlanRequest request = Request(n, 1, scene.map.get());
  TimeCaches(state, *scene.map, request.p_W[0]);
  state.counters["cells_per_uav"] = static_cast<double>(scene.table->num_offsets());
  state.counters["stacks_per_uav"] = static_cast<double>(scene.table->cells().size());
}

// The same caches from one shared read of the map (EntropyColumns over the n cameras), as
// MakeYawCostProblem builds them.
void BM_Dpso_PerceptionColumns(benchmark::State& state) {
  const Scene& scene = GetScene();
  const int n = static_cast<int>(state.range(0));
  const YawPlanRequest request = Request(n, 1, scene.map.get());
  TimeCaches(state, *scene.map, request.p_W[0], /*shared=*/true);
}

// The same caches on the map a flight reads: the OccupancyGrid ring buffer (20 x 20 x 4 m at
// 0.1 m, as the scenarios fly) after 26 camera frames of a forest flight went in, the four
// cameras around the middle of the path.
void BM_Dpso_PerceptionCache_Grid(benchmark::State& state) {
  static const auto built = [] {
    const mapping::testing::ForestFlight flight = mapping::testing::MakeForestFlight(1, 26);
    auto builder =
        std::make_unique<mapping::MapBuilder>(mapping::MapBuilderParams{}, flight.center_W);
    Rng rng(7);
    for (const auto& f : flight.frames) builder->OnOwnFrame(0.0, f.origin_W, f.points_W, &rng);
    return std::make_pair(std::move(builder), flight.center_W);
  }();
  const int n = static_cast<int>(state.range(0));
  std::vector<Eigen::Vector3d> cameras;
  for (int i = 0; i < n; ++i) {
    cameras.push_back(built.second + Eigen::Vector3d(-1.0 + 0.7 * (i % 2), -2.25 + 1.5 * i, 0.0));
  }
  TimeCaches(state, built.first->grid(), cameras);
}

// The one-off frustum table (per camera and map resolution).
void BM_Dpso_FrustumTable(benchmark::State& state) {
  double total_ms = 0.0;
  double cpu_ms = 0.0;
  double stacks = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    const FrustumCellTable table(CameraFrustum{}, kResolution, 360);
    stacks = static_cast<double>(table.cells().size());
    total_ms += Ms(std::chrono::steady_clock::now() - t0);
    cpu_ms += ThreadCpuMs() - c0;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["stacks"] = stacks;
}

// One UAV's whole yaw plan over m = 5 times (caches and 40 x 20 DPSO per t_k, sequential in k).
void BM_YawPlan(benchmark::State& state) {
  const Scene& scene = GetScene();
  const int n = static_cast<int>(state.range(0));
  const YawPlanRequest request = Request(n, 5, scene.map.get());
  const YawPlannerConfig config;
  Rng rng(2);
  double total_ms = 0.0;
  double cpu_ms = 0.0;
  double cost = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    const YawPlan plan = PlanYawsDpso(request, config, *scene.table, /*num_agents=*/1, 1, rng,
                                      [](int, int, int) { return true; });
    cost = plan.cost;
    total_ms += Ms(std::chrono::steady_clock::now() - t0);
    cpu_ms += ThreadCpuMs() - c0;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["cost"] = cost;
}

// The whole swarm's round at one t_k simulated on one core: n agents, full exchange, consensus.
void BM_Dpso_Round(benchmark::State& state) {
  const Scene& scene = GetScene();
  const int n = static_cast<int>(state.range(0));
  const YawPlanRequest request = Request(n, 1, scene.map.get());
  const YawPlannerConfig config;
  Rng rng(3);
  double total_ms = 0.0;
  double cpu_ms = 0.0;
  double bytes = 0.0;
  double cost = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    const YawCostProblem problem =
        MakeYawCostProblem(request, 0, request.current_yaw, config, *scene.table);
    const std::vector<const DpsoObjective*> problems(static_cast<std::size_t>(n), &problem);
    const DpsoRoundResult r =
        RunDpsoRound(problems, config.dpso, 1, 0, rng, [](int, int, int) { return true; });
    bytes = static_cast<double>(r.bytes_sent) / n;
    cost = r.final_best.front().cost;
    total_ms += Ms(std::chrono::steady_clock::now() - t0);
    cpu_ms += ThreadCpuMs() - c0;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["bytes_per_uav"] = bytes;
  state.counters["cost"] = cost;
}

}  // namespace

// BM_Dpso/4 is the figure (clipped overlap); BM_Dpso_Boost/4 computes f_ol with
// boost::geometry::intersection as the paper does.
BENCHMARK(BM_Dpso_Clip)->Name("BM_Dpso")->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_Boost)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_PerceptionCache)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_PerceptionColumns)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_PerceptionCache_Grid)->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_FrustumTable)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Dpso_Round)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_YawPlan)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace canopy::planner::active_sensing
