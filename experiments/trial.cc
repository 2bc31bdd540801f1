#include "experiments/trial.h"

#include "experiments/run_directory.h"
#include "experiments/simulation.h"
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
  if (resolved.outputs.video) {
    throw std::runtime_error("outputs.video: the renderer is not available in this build yet");
  }
  sim.Run();
  dir.Write("scenario.yaml", ScenarioToYaml(resolved));
  dir.Write("world.json", world_gen::WorldToJson(sim.world().world));
  dir.Write("trajectory.csv", sim.trajectory_csv());
  dir.Write("events.csv", sim.events_csv());
  dir.Write("metrics.json", MetricsToJson(sim.metrics()));
  dir.Commit();
  return sim.metrics();
}

}  // namespace canopy::experiments
