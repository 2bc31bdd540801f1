#include "experiments/reference_mission.h"

namespace canopy::experiments {

ReferenceMission::ReferenceMission(const ReferenceSpec& spec,
                                   const std::vector<Eigen::Vector3d>& starts, double start_yaw) {
  for (const Eigen::Vector3d& s : starts) references_.emplace_back(spec, s, start_yaw);
}

vehicles::FlatOutput ReferenceMission::Reference(int uav, double t) {
  return references_.at(static_cast<size_t>(uav)).Evaluate(t);
}

MissionFigures ReferenceMission::Figures(double) const {
  MissionFigures f;
  f.bandwidth_total_kbps = 0.0;
  return f;
}

}  // namespace canopy::experiments
