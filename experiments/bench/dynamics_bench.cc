// Dynamics throughput: N quadrotors (default 0.98 kg airframe) flying circles in the default
// forest, 1 kHz physics, 500 Hz SE(3) control, motor lag on. Counter rtf = sim s per wall s.

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "physics/world.h"
#include "vehicles/quadrotor.h"
#include "vehicles/se3_controller.h"
#include "world_gen/generators.h"

namespace canopy {
namespace {

// Circle of radius 0.8 m at 1 m/s about `c`, phase-shifted per vehicle.
vehicles::FlatOutput Circle(const Eigen::Vector3d& c, double phase, double t) {
  const double r = 0.8;
  const double w = 1.0 / r;
  const double a = w * t + phase;
  vehicles::FlatOutput f;
  f.p_W = c + r * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  f.v_W = r * w * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
  f.a_W = -r * w * w * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  f.j_W = r * w * w * w * Eigen::Vector3d(std::sin(a), -std::cos(a), 0.0);
  return f;
}

void BM_Dynamics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const world_gen::GeneratedWorld forest = world_gen::GenerateForest(world_gen::ForestParams{}, 1);
  physics::World world(forest.world);
  const auto model =
      std::make_shared<const vehicles::QuadrotorModel>(vehicles::QuadrotorParams::Default980g());
  const vehicles::Se3ControllerParams gains = vehicles::Se3ControllerParams::For(*model);
  // Circle centres on a 2 x 8 grid in the forest's start zone, clear of the trunks.
  std::vector<Eigen::Vector3d> centres;
  std::vector<vehicles::Quadrotor> uavs;
  uavs.reserve(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d c(-22.5 + 2.7 * (i % 2), -10.5 + 3.0 * (i / 2 % 8), 1.0 + 0.5 * (i / 16));
    centres.push_back(c);
    const vehicles::FlatOutput f0 = Circle(c, 0.3 * i, 0.0);
    physics::BodyState s;
    s.p_W = f0.p_W;
    s.v_W = f0.v_W;
    uavs.emplace_back(model, &world, s);
  }
  const double dt = world.time_step();
  constexpr int kStepsPerIteration = 1000;  // one sim second
  long long step = 0;
  for (auto _ : state) {
    for (int k = 0; k < kStepsPerIteration; ++k, ++step) {
      if (step % 2 == 0) {
        const double t = world.time();
        for (int i = 0; i < n; ++i) {
          const vehicles::ControlOutput u = vehicles::ComputeControl(
              *model, gains, uavs[i].state(), Circle(centres[i], 0.3 * i, t));
          uavs[i].SetRotorCommands(u.rotor_speed_cmd);
        }
      }
      for (auto& q : uavs) {
        q.StepMotors(dt);
        q.ApplyForces();
      }
      world.Step();
      if (!world.contacts().empty()) state.SkipWithError("unexpected contact");
    }
  }
  state.counters["rtf"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kStepsPerIteration * dt,
                         benchmark::Counter::kIsRate);
  // Sanity: every vehicle still on its circle.
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst,
                     (uavs[i].state().p_W - Circle(centres[i], 0.3 * i, world.time()).p_W).norm());
  }
  state.counters["max_tracking_error_m"] = worst;
}
BENCHMARK(BM_Dynamics)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace canopy
