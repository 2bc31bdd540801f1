#pragma once

#include <Eigen/Core>
#include <algorithm>

#include "planner/map_interfaces.h"

namespace canopy::planner {

/// A distance field with a virtual floor and ceiling: min(field(p), p_z - floor, ceiling - p_z).
/// Camera FOVs see trunks only near flight height, so unseen space above and below would look
/// free; the band keeps the formation planner at flight height (as ego-planner's virtual ceiling
/// and ground do). Gradient: that of whichever term is smallest.
class FlightBandField final : public DistanceField {
 public:
  /// `floor_z` < `ceiling_z`, m, W.
  FlightBandField(const DistanceField* field, double floor_z, double ceiling_z)
      : field_(field), floor_z_(floor_z), ceiling_z_(ceiling_z) {}

  double Distance(const Eigen::Vector3d& p_W) const override {
    return std::min({field_->Distance(p_W), p_W.z() - floor_z_, ceiling_z_ - p_W.z()});
  }

  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const override {
    double d = field_->DistanceAndGradient(p_W, gradient_W);
    const double to_floor = p_W.z() - floor_z_;
    const double to_ceiling = ceiling_z_ - p_W.z();
    if (to_floor < d) {
      d = to_floor;
      *gradient_W = Eigen::Vector3d::UnitZ();
    }
    if (to_ceiling < d) {
      d = to_ceiling;
      *gradient_W = -Eigen::Vector3d::UnitZ();
    }
    return d;
  }

  bool InMap(const Eigen::Vector3d& p_W) const override { return field_->InMap(p_W); }
  Eigen::Vector3d MapMin() const override { return field_->MapMin(); }
  Eigen::Vector3d MapMax() const override { return field_->MapMax(); }

 private:
  const DistanceField* field_;
  double floor_z_;
  double ceiling_z_;
};

}  // namespace canopy::planner
