#pragma once

#include <vector>

#include "experiments/mission.h"
#include "experiments/reference_trajectory.h"
#include "experiments/scenario.h"

namespace canopy::experiments {

/// Every UAV tracks the same analytic reference (hover, step, circle, figure-eight), offset by
/// its start position; no planner, no network.
class ReferenceMission : public Mission {
 public:
  ReferenceMission(const ReferenceSpec& spec, const std::vector<Eigen::Vector3d>& starts,
                   double start_yaw);

  void BeforeControl(std::int64_t, double) override {}
  vehicles::FlatOutput Reference(int uav, double t) override;
  bool has_goal() const override { return false; }
  /// No traffic at all: the total bandwidth is 0 kbps.
  MissionFigures Figures(double duration_s) const override;

 private:
  std::vector<ReferenceTrajectory> references_;
};

}  // namespace canopy::experiments
