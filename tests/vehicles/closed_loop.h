#pragma once

// Test helper: one vehicle flown closed loop at 1 kHz physics / 500 Hz control with motor lag.

#include <functional>
#include <vector>

#include "physics/world.h"
#include "vehicles/quadrotor.h"
#include "vehicles/se3_controller.h"

namespace canopy::vehicles::testing {

struct FlightLog {
  std::vector<double> t;
  std::vector<physics::BodyState> states;
  std::vector<FlatOutput> refs;
  std::vector<Eigen::Vector4d> rotor_speeds;
  std::vector<physics::ContactEvent> contacts;
};

inline FlightLog FlyClosedLoop(physics::World* world, Quadrotor* vehicle,
                               const Se3ControllerParams& gains,
                               const std::function<FlatOutput(double)>& ref, double duration,
                               int physics_steps_per_control = 2) {
  FlightLog log;
  const double dt = world->time_step();
  const double t0 = world->time();
  const int num_steps = static_cast<int>(std::lround(duration / dt));
  for (int n = 0; n < num_steps; ++n) {
    if (n % physics_steps_per_control == 0) {
      const ControlOutput u =
          ComputeControl(vehicle->model(), gains, vehicle->state(), ref(world->time() - t0));
      vehicle->SetRotorCommands(u.rotor_speed_cmd);
    }
    vehicle->StepMotors(dt);
    vehicle->ApplyForces();
    world->Step();
    const double t = world->time() - t0;
    log.t.push_back(t);
    log.states.push_back(vehicle->state());
    log.refs.push_back(ref(t));
    log.rotor_speeds.push_back(vehicle->rotors().speed);
    for (const physics::ContactEvent& e : world->contacts()) log.contacts.push_back(e);
  }
  return log;
}

/// Hover-start state at p_W with velocity v_W, level.
inline physics::BodyState StartAt(const Eigen::Vector3d& p_W,
                                  const Eigen::Vector3d& v_W = Eigen::Vector3d::Zero()) {
  physics::BodyState s;
  s.p_W = p_W;
  s.v_W = v_W;
  return s;
}

}  // namespace canopy::vehicles::testing
