#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "physics/world.h"
#include "vehicles/se3_controller.h"

namespace canopy::experiments {

/// One UAV at one record instant.
struct UavSample {
  int agent = 0;
  physics::BodyState state;
  Eigen::Vector4d rotor_speed = Eigen::Vector4d::Zero();  ///< rad/s.
  vehicles::FlatOutput reference;                         ///< What its controller tracked.
  bool crashed = false;
};

/// Every UAV at one record instant, with the swarm's figures at that instant.
struct RecordStep {
  double t = 0.0;  ///< Sim time, s.
  double e_dist = 0.0;       ///< Formation distortion, Eq. (14); NaN for reference missions.
  double fov_overlap = 0.0;  ///< FOV overlap rate, [0, 1]; NaN for reference missions.
  std::vector<UavSample> uavs;
};

/// The record of a flight at the record rate: the samples themselves (metrics are computed from
/// them) and trajectory.csv, whose header and every row come from one list of fields.
class FlightRecorder {
 public:
  FlightRecorder();

  /// Appends an instant (one CSV row per UAV).
  void Add(RecordStep step);

  const std::vector<RecordStep>& steps() const { return steps_; }
  /// trajectory.csv text, header included. Rows are formatted when first asked for, not at Add:
  /// a flight that is stepped and never written does not pay for text it does not use.
  const std::string& csv() const;
  /// Executed path of each UAV so far.
  const std::vector<std::vector<Eigen::Vector3d>>& trails() const { return trails_; }

  /// The CSV header line (without the newline).
  static std::string Header();

 private:
  std::vector<RecordStep> steps_;
  mutable std::string csv_;     ///< The text of steps_[0, csv_steps_).
  mutable size_t csv_steps_ = 0;
  std::vector<std::vector<Eigen::Vector3d>> trails_;
};

}  // namespace canopy::experiments
