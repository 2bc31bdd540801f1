#include "experiments/trial.h"

#include <fmt/format.h>

#include <cmath>
#include <iostream>

#include "experiments/flight_render.h"
#include "experiments/run_directory.h"
#include "experiments/simulation.h"
#include "render/image.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {
namespace {

// The map of UAV 0 at the end of a flight: its occupied cells (CSV, W) and a slice of its ESDF
// at the start height as a PNG (red inside obstacles, blue to white with distance, 2 m cap).
void DumpMap(const Simulation& sim, RunDirectoryWriter* dir) {
  const planner::Autopilot* ap = sim.autopilot(0);
  if (!ap) return;
  const auto& grid = ap->map().grid();
  std::string csv = "x,y,z\n";
  for (const Eigen::Vector3i& c : grid.OccupiedCells()) {
    const Eigen::Vector3d p = grid.CellCenter(c);
    csv += fmt::format("{:.3f},{:.3f},{:.3f}\n", p.x(), p.y(), p.z());
  }
  dir->Write("map_occupied.csv", csv);
  const Eigen::Vector3d lo = grid.WindowMin();
  const Eigen::Vector3d hi = grid.WindowMax();
  const double res = grid.resolution();
  const int w = static_cast<int>(std::lround((hi.x() - lo.x()) / res));
  const int h = static_cast<int>(std::lround((hi.y() - lo.y()) / res));
  render::Image img = render::Image::Blank(w, h);
  const double z = sim.world().start_W.z();
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const Eigen::Vector3d p(lo.x() + (col + 0.5) * res, hi.y() - (row + 0.5) * res, z);
      const double d = ap->map().esdf().Distance(p);
      std::uint8_t* px = img.At(col, row);
      if (d <= 0.0) {
        px[0] = 200, px[1] = 30, px[2] = 30;
      } else {
        const double u = std::min(1.0, d / 2.0);
        px[0] = static_cast<std::uint8_t>(40 + 215 * u);
        px[1] = static_cast<std::uint8_t>(60 + 195 * u);
        px[2] = 255;
      }
    }
  }
  render::WritePng(img, dir->TempPath("map_esdf_slice.png").string());
}

}  // namespace

Metrics RunTrial(const Scenario& scenario, const TrialOptions& options) {
  Scenario resolved = scenario;
  if (options.video) resolved.outputs.video = *options.video;
  RunDirectoryWriter dir(options.out_dir);
  const std::unique_ptr<Simulation> built = BuildSimulation(resolved);
  Simulation& sim = *built;
  // The resolved scenario spells out the generated start and goal too.
  resolved.start_W = sim.world().start_W;
  resolved.goal_W = sim.world().goal_W;
  std::unique_ptr<render::FlightVideo> video;
  if (resolved.outputs.video) {
    auto opened = render::FlightVideo::Open(sim.world().world, dir.TempPath("video.mp4").string(),
                                            VideoOptions(resolved, resolved.outputs.view));
    if (opened.status != render::RenderStatus::kOk) {
      throw std::runtime_error("outputs.video: cannot render: " + opened.message);
    }
    video = std::move(opened.video);
  }
  if (video) {
    sim.Run([&](const Simulation& s) { video->AddFrame(SceneFromSimulation(s)); },
            resolved.outputs.video_fps);
    video->Close();
  } else {
    sim.Run();
  }
  dir.Write("scenario.yaml", ScenarioToYaml(resolved));
  dir.Write("world.json", world_gen::WorldToJson(sim.world().world));
  dir.Write("trajectory.csv", sim.trajectory_csv());
  dir.Write("events.csv", sim.events_csv());
  if (resolved.outputs.topdown) {
    const LoggedFlight flight = ParseTrajectoryCsv(sim.trajectory_csv(), "trajectory.csv");
    render::WritePng(TopDownFromLog(sim.world().world, flight, resolved, sim.world().start_W,
                                    sim.world().goal_W),
                     dir.TempPath("topdown.png").string());
  }
  if (resolved.outputs.dump_map) DumpMap(sim, &dir);
  if (resolved.outputs.plans) dir.Write("plans.jsonl", sim.plans_jsonl());
  dir.Write("metrics.json", MetricsToJson(sim.metrics()));
  dir.Commit();
  return sim.metrics();
}

}  // namespace canopy::experiments
