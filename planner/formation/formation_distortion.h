#pragma once

#include <Eigen/Core>
#include <vector>

namespace canopy::planner::formation {

/// Formation distortion e_dist, Eq. (14) Peng et al., as fixed in PAPER.md section 3:
///   e_dist = min over R in SO(3), s >= 0, t of  sum_i || p_ref_i - (s R p_cur_i + t) ||^2,
/// i.e. the current positions are mapped onto the reference (not the other way round), so the
/// value is in the reference formation's units (m^2) and does not depend on how far the swarm
/// has scaled itself down. Solved in closed form by Umeyama (1991), reflections excluded.
/// `reference` and `current` must have the same size (>= 1); any frames (the value is invariant
/// to a similarity transform of `current`). Throws std::invalid_argument on a size mismatch.
double FormationDistortion(const std::vector<Eigen::Vector3d>& reference,
                           const std::vector<Eigen::Vector3d>& current);

/// The optimal similarity of FormationDistortion: p_ref ~ scale * rotation * p_cur + translation.
struct SimilarityTransform {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double residual = 0.0;  ///< The minimised sum of squared distances, m^2 (= e_dist).
};

/// Umeyama's least-squares similarity mapping `current` onto `reference` (rotation proper).
SimilarityTransform AlignSimilarity(const std::vector<Eigen::Vector3d>& reference,
                                    const std::vector<Eigen::Vector3d>& current);

/// Running mean and maximum of per-instant e_dist values for metrics (e_dist_mean, e_dist_max).
class FormationDistortionStats {
 public:
  /// Adds one instant's value; throws std::invalid_argument when not finite or negative.
  void Add(double e_dist);
  int count() const { return count_; }
  /// Mean of the values added, 0 when none.
  double mean() const { return count_ > 0 ? sum_ / count_ : 0.0; }
  /// Maximum of the values added, 0 when none.
  double max() const { return max_; }

 private:
  int count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
};

}  // namespace canopy::planner::formation
