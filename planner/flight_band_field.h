#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>

#include "planner/map_interfaces.h"

namespace canopy::planner {

/// A distance field bounded by a virtual floor, a virtual ceiling and the walls of an operating
/// area: min(field(p), p_z - floor, ceiling - p_z, distance to the area's xy border).
/// Camera FOVs see trunks only near flight height, so unseen space above and below would look
/// free, and a formation must fly through the forest, not around it; the bounds keep the
/// formation planner inside (as ego-planner's virtual ceiling, ground and bounded map do).
/// Gradient: that of whichever term is smallest.
class FlightBandField final : public DistanceField {
 public:
  /// `floor_z` < `ceiling_z`, m, W; `area_min` < `area_max` (xy, W; infinite for none).
  FlightBandField(const DistanceField* field, double floor_z, double ceiling_z,
                  const Eigen::Vector2d& area_min = Eigen::Vector2d::Constant(-kInf),
                  const Eigen::Vector2d& area_max = Eigen::Vector2d::Constant(kInf))
      : field_(field), floor_z_(floor_z), ceiling_z_(ceiling_z), area_min_(area_min),
        area_max_(area_max) {}

  double Distance(const Eigen::Vector3d& p_W) const override {
    Eigen::Vector3d unused;
    return Bound(p_W, field_->Distance(p_W), &unused);
  }

  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const override {
    return Bound(p_W, field_->DistanceAndGradient(p_W, gradient_W), gradient_W);
  }

  bool InMap(const Eigen::Vector3d& p_W) const override { return field_->InMap(p_W); }
  Eigen::Vector3d MapMin() const override { return field_->MapMin(); }
  Eigen::Vector3d MapMax() const override { return field_->MapMax(); }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  double Bound(const Eigen::Vector3d& p, double d, Eigen::Vector3d* gradient) const {
    const double candidates[6] = {p.z() - floor_z_,        ceiling_z_ - p.z(),
                                  p.x() - area_min_.x(),   area_max_.x() - p.x(),
                                  p.y() - area_min_.y(),   area_max_.y() - p.y()};
    const Eigen::Vector3d normals[6] = {Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ(),
                                        Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(),
                                        Eigen::Vector3d::UnitY(),  -Eigen::Vector3d::UnitY()};
    for (int k = 0; k < 6; ++k) {
      if (candidates[k] < d) {
        d = candidates[k];
        *gradient = normals[k];
      }
    }
    return d;
  }

  const DistanceField* field_;
  double floor_z_;
  double ceiling_z_;
  Eigen::Vector2d area_min_;
  Eigen::Vector2d area_max_;
};

}  // namespace canopy::planner
