// Occupancy insertion and ESDF update on forest camera frames (as in the tests), and the
// bytes per map message of the GMM and raw-cloud modes.

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <vector>

#include "planner/mapping/map_builder.h"
#include "planner/mapping/resample.h"
#include "planner/mapping/voxel_downsample.h"
#include "test_support/forest_frames.h"

namespace canopy::planner::mapping {
namespace {

struct Prepared {
  testing::ForestFlight flight;
  std::vector<std::vector<std::uint8_t>> gmm_messages;
  std::vector<std::vector<std::uint8_t>> raw_messages;
};

const Prepared& Data() {
  static const Prepared data = [] {
    Prepared p;
    p.flight = testing::MakeForestFlight(1, 26);
    MapBuilderParams gp;
    MapBuilderParams rp;
    rp.share_mode = ShareMode::kRawCloud;
    MapBuilder g(gp, p.flight.center_W);
    MapBuilder r(rp, p.flight.center_W);
    Rng rng(7);
    for (const auto& f : p.flight.frames) {
      p.gmm_messages.push_back(g.OnOwnFrame(0.0, f.origin_W, f.points_W, &rng));
      p.raw_messages.push_back(r.OnOwnFrame(0.0, f.origin_W, f.points_W, nullptr));
    }
    return p;
  }();
  return data;
}

double MeanSize(const std::vector<std::vector<std::uint8_t>>& messages) {
  double s = 0.0;
  for (const auto& m : messages) s += static_cast<double>(m.size());
  return s / static_cast<double>(messages.size());
}

// Receiving one message: parse, resample (GMM) and raycast into the grid.
// `hit_thickness`, `miss_skip`, `trunk_fill`: OccupancyGridParams::hit_thickness,
// miss_skip_distance and trunk_fill_max_radius (0, 0 and 0: the plain inverse sensor model; the
// defaults, as flown, are 0.5 m, 0.2 m and 1 m).
void RunInsert(benchmark::State& state, const std::vector<std::vector<std::uint8_t>>& messages,
               double hit_thickness = 0.0, double miss_skip = 0.0, double trunk_fill = 0.0) {
  const Prepared& data = Data();
  MapBuilderParams params;
  params.grid.hit_thickness = hit_thickness;
  params.grid.miss_skip_distance = miss_skip;
  params.grid.trunk_fill_max_radius = trunk_fill;
  MapBuilder builder(params, data.flight.center_W);
  std::size_t i = 0;
  double total_ms = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    builder.OnMessage(messages[i % messages.size()]);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++i;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["bytes"] = MeanSize(messages);
}

void BM_OccupancyInsert_GmmMessage(benchmark::State& state) {
  RunInsert(state, Data().gmm_messages);
}
BENCHMARK(BM_OccupancyInsert_GmmMessage)->Unit(benchmark::kMillisecond);

void BM_OccupancyInsert_GmmMessage_Thickness(benchmark::State& state) {
  RunInsert(state, Data().gmm_messages, 0.5, 0.2, 1.0);  // as flown
}
BENCHMARK(BM_OccupancyInsert_GmmMessage_Thickness)->Unit(benchmark::kMillisecond);

void BM_OccupancyInsert_RawMessage(benchmark::State& state) {
  RunInsert(state, Data().raw_messages);
}
BENCHMARK(BM_OccupancyInsert_RawMessage)->Unit(benchmark::kMillisecond);

// A raw cloud (what an own frame inserts) with the map's defaults: its points are measured, so
// the trunks they show are fitted and filled (trunk_fill_max_radius). /0 without the fill.
void BM_OccupancyInsert_RawMessage_AsFlown(benchmark::State& state) {
  RunInsert(state, Data().raw_messages, 0.5, 0.2, state.range(0) != 0 ? 1.0 : 0.0);
}
BENCHMARK(BM_OccupancyInsert_RawMessage_AsFlown)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One frame's ESDF update: the map holds frames 0..9; each iteration starts from that state
// (copied outside the timing), receives one later frame and updates the ESDF.
void BM_EsdfUpdate(benchmark::State& state) {
  const Prepared& data = Data();
  MapBuilder base(MapBuilderParams{}, data.flight.center_W);
  for (int k = 0; k < 10; ++k) base.OnMessage(data.gmm_messages[k]);
  base.UpdateEsdf();
  std::size_t i = 0;
  double total_ms = 0.0;
  double cells = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto builder = std::make_unique<MapBuilder>(base);
    builder->OnMessage(data.gmm_messages[10 + i % 16]);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    cells += static_cast<double>(builder->UpdateEsdf());
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    state.PauseTiming();
    builder.reset();
    state.ResumeTiming();
    ++i;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cells"] = cells / static_cast<double>(state.iterations());
}
BENCHMARK(BM_EsdfUpdate)->Unit(benchmark::kMillisecond)->Iterations(40);

// Whole window (after a Recenter).
void BM_EsdfUpdate_FullWindow(benchmark::State& state) {
  const Prepared& data = Data();
  MapBuilder builder(MapBuilderParams{}, data.flight.center_W);
  for (const auto& m : data.gmm_messages) builder.OnMessage(m);
  Esdf esdf(MapBuilderParams{}.esdf, builder.grid());
  for (auto _ : state) esdf.UpdateAll(builder.grid());
  state.counters["cells"] = static_cast<double>(builder.grid().size_cells().prod());
}
BENCHMARK(BM_EsdfUpdate_FullWindow)->Unit(benchmark::kMillisecond);

// Bytes per message for a typical frame (no timing: the counters are the result).
void BM_MapMessage_Bytes(benchmark::State& state) {
  const Prepared& data = Data();
  for (auto _ : state) benchmark::DoNotOptimize(data.gmm_messages.size());
  const double gmm = MeanSize(data.gmm_messages);
  const double raw = MeanSize(data.raw_messages);
  state.counters["gmm_bytes"] = gmm;
  state.counters["raw_bytes"] = raw;
  state.counters["raw_over_gmm"] = raw / gmm;
  // kbps per UAV when every frame is shared at 1 Hz.
  state.counters["gmm_kbps_at_1Hz"] = gmm * 8.0 / 1000.0;
  state.counters["raw_kbps_at_1Hz"] = raw * 8.0 / 1000.0;
}
BENCHMARK(BM_MapMessage_Bytes);

}  // namespace
}  // namespace canopy::planner::mapping
