#include "planner/formation/formation_distortion.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/check.h"

namespace canopy::planner::formation {

SimilarityTransform AlignSimilarity(const std::vector<Eigen::Vector3d>& reference,
                                    const std::vector<Eigen::Vector3d>& current) {
  CANOPY_REQUIRE(reference.size() == current.size() && !reference.empty(),
                 "reference has " << reference.size() << " points, current " << current.size());
  const double n = static_cast<double>(reference.size());
  Eigen::Vector3d mu_ref = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_cur = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < reference.size(); ++i) {
    mu_ref += reference[i];
    mu_cur += current[i];
  }
  mu_ref /= n;
  mu_cur /= n;
  double var_ref = 0.0;
  double var_cur = 0.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < reference.size(); ++i) {
    const Eigen::Vector3d y = reference[i] - mu_ref;
    const Eigen::Vector3d x = current[i] - mu_cur;
    var_ref += y.squaredNorm();
    var_cur += x.squaredNorm();
    cov += y * x.transpose();
  }
  // Umeyama (1991), Eqs. (38)-(42), with sums instead of means.
  SimilarityTransform out;
  if (var_cur <= 1e-300) {
    // All current points coincide: the best similarity collapses the reference to its centroid.
    out.scale = 0.0;
    out.translation = mu_ref;
    out.residual = var_ref;
    return out;
  }
  // Dynamic-size SVD: GCC 12 reports a false maybe-uninitialized inside the fixed-size one.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(cov),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  const Eigen::VectorXd singular = svd.singularValues();
  Eigen::Vector3d sign = Eigen::Vector3d::Ones();
  if (u.determinant() * v.determinant() < 0.0) sign.z() = -1.0;
  const double trace_ds = singular(0) * sign(0) + singular(1) * sign(1) + singular(2) * sign(2);
  out.rotation = u * sign.asDiagonal() * v.transpose();
  out.scale = trace_ds / var_cur;
  out.translation = mu_ref - out.scale * out.rotation * mu_cur;
  out.residual = std::max(0.0, var_ref - trace_ds * trace_ds / var_cur);
  return out;
}

double FormationDistortion(const std::vector<Eigen::Vector3d>& reference,
                           const std::vector<Eigen::Vector3d>& current) {
  return AlignSimilarity(reference, current).residual;
}

void FormationDistortionStats::Add(double e_dist) {
  CANOPY_REQUIRE(std::isfinite(e_dist) && e_dist >= 0.0, "e_dist = " << e_dist);
  ++count_;
  sum_ += e_dist;
  max_ = std::max(max_, e_dist);
}

}  // namespace canopy::planner::formation
