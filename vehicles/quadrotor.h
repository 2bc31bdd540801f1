#pragma once

#include <Eigen/Core>
#include <memory>

#include "physics/world.h"
#include "vehicles/quadrotor_model.h"

namespace canopy::vehicles {

/// Rotor speeds of one vehicle.
struct RotorState {
  Eigen::Vector4d speed = Eigen::Vector4d::Zero();    ///< Actual rotor speeds, rad/s.
  Eigen::Vector4d command = Eigen::Vector4d::Zero();  ///< Commanded speeds (saturated), rad/s.
};

/// One vehicle: a shared immutable model, its rigid body in a physics::World and its motor
/// state. Per physics step: StepMotors(dt), ApplyForces(), then World::Step().
class Quadrotor {
 public:
  /// Adds the vehicle's body to `world` (not owned; must outlive this object) at `initial`.
  /// Rotors start at the hover speed, commanded to it.
  Quadrotor(std::shared_ptr<const QuadrotorModel> model, physics::World* world,
            const physics::BodyState& initial);

  /// Sets the rotor speed commands, rad/s, saturated to [min_speed, max_speed]. Ignored once
  /// crashed. Throws std::invalid_argument on non-finite commands.
  void SetRotorCommands(const Eigen::Vector4d& speed_cmd);
  /// Sets the actual rotor speeds and commands directly (e.g. idle on the ground), rad/s,
  /// saturated to the limits.
  void SetRotorSpeeds(const Eigen::Vector4d& speed);
  /// Advances the first-order motor lag by dt (s, > 0), exactly discretised:
  /// w += (cmd - w) (1 - exp(-dt / tau)).
  void StepMotors(double dt);
  /// Applies each rotor's thrust kf w^2 along body z at its rotor position, the rotors' drag
  /// torque about body z and the linear body drag. Call before every World::Step.
  void ApplyForces();

  physics::BodyState state() const;
  /// Puts the body at `state` (the kinematic vehicle mode); ignored once crashed. Throws
  /// std::invalid_argument on a non-finite state.
  void Teleport(const physics::BodyState& state);
  int body() const { return body_; }
  const RotorState& rotors() const { return rotors_; }
  const QuadrotorModel& model() const { return *model_; }
  std::shared_ptr<const QuadrotorModel> shared_model() const { return model_; }

  bool crashed() const { return crashed_; }
  /// From now on the rotors are stopped and commands ignored; the body falls under physics.
  void MarkCrashed();

 private:
  std::shared_ptr<const QuadrotorModel> model_;
  physics::World* world_;
  int body_ = -1;
  RotorState rotors_;
  bool crashed_ = false;
  double lag_dt_ = -1.0;   // dt of the cached lag factor
  double lag_gain_ = 0.0;  // 1 - exp(-lag_dt_ / tau)
};

}  // namespace canopy::vehicles
