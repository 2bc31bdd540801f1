#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <span>

#include "planner/map_interfaces.h"

namespace canopy::planner {

/// A distance field lowered by a decorator: min(field(p), what Lower adds), with the gradient of
/// whichever term is smallest. The decorators below differ only in Lower.
class LoweredField : public DistanceField {
 public:
  double Distance(const Eigen::Vector3d& p_W) const final {
    Eigen::Vector3d unused;
    return Lower(p_W, field_->Distance(p_W), &unused);
  }

  double DistanceAndGradient(const Eigen::Vector3d& p_W,
                             Eigen::Vector3d* gradient_W) const final {
    return Lower(p_W, field_->DistanceAndGradient(p_W, gradient_W), gradient_W);
  }

  bool InMap(const Eigen::Vector3d& p_W) const final { return field_->InMap(p_W); }
  Eigen::Vector3d MapMin() const final { return field_->MapMin(); }
  Eigen::Vector3d MapMax() const final { return field_->MapMax(); }

 protected:
  explicit LoweredField(const DistanceField* field) : field_(field) {}
  /// min(d, the decorator's own distance at p); sets *gradient when its own term is smaller.
  virtual double Lower(const Eigen::Vector3d& p, double d, Eigen::Vector3d* gradient) const = 0;

 private:
  const DistanceField* field_;
};

/// A distance field bounded by a virtual floor, a virtual ceiling and the walls of an operating
/// area: min(field(p), p_z - floor, ceiling - p_z, distance to the area's xy border).
/// Camera FOVs see trunks only near flight height, so unseen space above and below would look
/// free, and a formation must fly through the forest, not around it; the bounds keep the
/// formation planner inside (as ego-planner's virtual ceiling, ground and bounded map do).
/// Gradient: that of whichever term is smallest.
class FlightBandField final : public LoweredField {
 public:
  /// `floor_z` < `ceiling_z`, m, W; `area_min` < `area_max` (xy, W; infinite for none).
  FlightBandField(const DistanceField* field, double floor_z, double ceiling_z,
                  const Eigen::Vector2d& area_min = Eigen::Vector2d::Constant(-kInf),
                  const Eigen::Vector2d& area_max = Eigen::Vector2d::Constant(kInf))
      : LoweredField(field), floor_z_(floor_z), ceiling_z_(ceiling_z), area_min_(area_min),
        area_max_(area_max) {}

  static constexpr double kInf = std::numeric_limits<double>::infinity();

 private:
  double Lower(const Eigen::Vector3d& p, double d, Eigen::Vector3d* gradient) const override {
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

  double floor_z_;
  double ceiling_z_;
  Eigen::Vector2d area_min_;
  Eigen::Vector2d area_max_;
};

/// A distance field with virtual vertical posts of radius `radius` about given xy points:
/// min(field(p), |p_xy - c_xy| - radius over the posts c). The autopilot places one where its
/// last solves found no safe way through (the tightest point of the unsafe result), so that the
/// next solves look for another gap, a topologically different path, instead of failing in the
/// same one tick after tick. Gradient: that of whichever term is smallest.
class BlockedPointsField final : public LoweredField {
 public:
  /// `field` non-null; `points` (W) and the field must outlive this; `radius` > 0, m.
  BlockedPointsField(const DistanceField* field, std::span<const Eigen::Vector3d> points,
                     double radius)
      : LoweredField(field), points_(points), radius_(radius) {}

 private:
  double Lower(const Eigen::Vector3d& p, double d, Eigen::Vector3d* gradient) const override {
    for (const Eigen::Vector3d& c : points_) {
      const Eigen::Vector2d offset = p.head<2>() - c.head<2>();
      const double r = offset.norm();
      if (r - radius_ < d) {
        d = r - radius_;
        *gradient = r > 0.0 ? Eigen::Vector3d(offset.x() / r, offset.y() / r, 0.0)
                            : Eigen::Vector3d::UnitX();
      }
    }
    return d;
  }

  std::span<const Eigen::Vector3d> points_;
  double radius_;
};

}  // namespace canopy::planner
