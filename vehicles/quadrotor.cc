#include "vehicles/quadrotor.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

namespace canopy::vehicles {

Quadrotor::Quadrotor(std::shared_ptr<const QuadrotorModel> model, physics::World* world,
                     const physics::BodyState& initial)
    : model_(std::move(model)), world_(world) {
  if (!model_) throw std::invalid_argument("Quadrotor::Quadrotor: model is null");
  if (!world_) throw std::invalid_argument("Quadrotor::Quadrotor: world is null");
  const QuadrotorParams& p = model_->params();
  physics::RigidBodyParams body;
  body.mass = p.mass;
  body.inertia_B = p.inertia_B;
  body.collision_radius = p.collision_radius;
  body.collision_height = p.collision_height;
  body_ = world_->AddBody(body, initial);
  rotors_.speed.setConstant(model_->HoverSpeed());
  rotors_.command = rotors_.speed;
}

void Quadrotor::SetRotorCommands(const Eigen::Vector4d& speed_cmd) {
  if (!speed_cmd.allFinite()) {
    throw std::invalid_argument("Quadrotor::SetRotorCommands: speed_cmd must be finite");
  }
  if (crashed_) return;
  rotors_.command = speed_cmd.cwiseMax(model_->min_speed()).cwiseMin(model_->max_speed());
}

void Quadrotor::Teleport(const physics::BodyState& state) {
  if (!physics::IsFinite(state)) {
    throw std::invalid_argument("Quadrotor::Teleport: state must be finite");
  }
  if (crashed_) return;
  world_->SetBodyState(body_, state);
}

void Quadrotor::SetRotorSpeeds(const Eigen::Vector4d& speed) {
  if (!speed.allFinite()) {
    throw std::invalid_argument("Quadrotor::SetRotorSpeeds: speed must be finite");
  }
  if (crashed_) return;
  rotors_.speed = speed.cwiseMax(model_->min_speed()).cwiseMin(model_->max_speed());
  rotors_.command = rotors_.speed;
}

void Quadrotor::StepMotors(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("Quadrotor::StepMotors: dt must be finite and > 0, got " +
                                std::to_string(dt));
  }
  if (dt != lag_dt_) {
    lag_dt_ = dt;
    lag_gain_ = -std::expm1(-dt / model_->motor_time_constant());
  }
  rotors_.speed += (rotors_.command - rotors_.speed) * lag_gain_;
}

void Quadrotor::ApplyForces() {
  const physics::BodyState s = world_->GetBodyState(body_);
  const Eigen::Matrix3d R_WB = s.q_WB.toRotationMatrix();
  const Eigen::Vector3d z_W = R_WB.col(2);
  double yaw_torque = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double w2 = rotors_.speed[i] * rotors_.speed[i];
    if (w2 > 0.0) {
      world_->ApplyForceAtPoint(body_, model_->kf() * w2 * z_W,
                                s.p_W + R_WB * model_->RotorPosition_B(i));
    }
    yaw_torque += model_->RotorDirection(i) * model_->km() * w2;
  }
  if (yaw_torque != 0.0) world_->ApplyTorque(body_, yaw_torque * z_W);
  const Eigen::Vector3d& drag = model_->params().linear_drag_B;
  if (!drag.isZero(0.0)) {
    const Eigen::Vector3d f_B = -drag.cwiseProduct(R_WB.transpose() * s.v_W);
    world_->ApplyForceAtPoint(body_, R_WB * f_B, s.p_W);
  }
}

physics::BodyState Quadrotor::state() const { return world_->GetBodyState(body_); }

void Quadrotor::MarkCrashed() {
  crashed_ = true;
  rotors_.speed.setZero();
  rotors_.command.setZero();
}

}  // namespace canopy::vehicles
