// Offscreen rendering throughput: the default forest (world_gen::GenerateForest({}, 1)), 4 UAVs
// with FOV frusta, planned trajectories and trails, chase view, 4x MSAA, read-back included.
// BM_Render_HudVideo adds the OpenCV HUD and H.264 (or mp4v) encoding into a temporary .mp4.
// On CPU-only machines this is Mesa llvmpipe; LP_NUM_THREADS sets its thread count.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "render/demo_scene.h"
#include "render/flight_video.h"
#include "render/renderer.h"
#include "world_gen/generators.h"

namespace canopy::render {
namespace {

constexpr double kFrameDt = 1.0 / 30.0;

void RenderFrames(benchmark::State& state, int width, int height, bool hud_and_video) {
  const world_gen::GeneratedWorld generated = world_gen::GenerateForest({}, 1);
  FlightVideoOptions options;
  options.render.width = width;
  options.render.height = height;
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("canopy_render_bench_" + std::to_string(width) + "x" + std::to_string(height) + ".mp4"))
          .string();
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<FlightVideo> video;
  if (hud_and_video) {
    FlightVideo::OpenResult opened = FlightVideo::Open(generated.world, path, options);
    if (opened.status != RenderStatus::kOk) {
      state.SkipWithError(("rendering unavailable: " + opened.message).c_str());
      return;
    }
    video = std::move(opened.video);
    state.SetLabel(opened.message);
  } else {
    Renderer::CreateResult created = Renderer::Create(generated.world, options.render);
    if (created.status != RenderStatus::kOk) {
      state.SkipWithError(("rendering unavailable: " + created.message).c_str());
      return;
    }
    renderer = std::move(created.renderer);
    state.SetLabel(created.message);
  }
  const DemoFlightParams demo;
  double t = 2.0;
  for (auto _ : state) {
    const SceneFrame frame = MakeDemoFrame(generated, demo, t);
    if (video) {
      benchmark::DoNotOptimize(video->AddFrame(frame).rgb.data());
    } else {
      benchmark::DoNotOptimize(renderer->Render(frame, options.views[0]).rgb.data());
    }
    t += kFrameDt;
  }
  if (video) video->Close();
  std::filesystem::remove(path);
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["ms"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-3,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

const bool kRegistered = [] {
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{1280, 720}}) {
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    benchmark::RegisterBenchmark(("BM_Render/" + size).c_str(), RenderFrames, w, h, false)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Render_HudVideo/" + size).c_str(), RenderFrames, w, h, true)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace
}  // namespace canopy::render
