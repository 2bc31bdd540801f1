#include "experiments/trial.h"

#include <iostream>

#include "experiments/flight_render.h"
#include "experiments/run_directory.h"
#include "experiments/simulation.h"
#include "render/image.h"
#include "world_gen/world_io.h"

namespace canopy::experiments {

Metrics RunTrial(const Scenario& scenario, const TrialOptions& options) {
  Scenario resolved = scenario;
  if (options.video) resolved.outputs.video = *options.video;
  RunDirectoryWriter dir(options.out_dir);
  Simulation sim(resolved);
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
  dir.Write("metrics.json", MetricsToJson(sim.metrics()));
  dir.Commit();
  return sim.metrics();
}

}  // namespace canopy::experiments
