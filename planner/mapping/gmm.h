#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "common/random.h"

namespace canopy::planner::mapping {

/// Settings of the EM fit of a Gaussian mixture to one frame's point cloud (PAPER.md sec. 1).
/// K = ceil(N / points_per_component), at most max_components: typical frames of the tests'
/// forest camera (160 x 120, 60 deg, 5 m) reach K_max = 12, so a GMM message is at most
/// 48 + 12 x 14 = 216 bytes (map_message.h). The defaults trade the message size and the fidelity
/// of the map rebuilt from the GMMs (map_builder_test) against the fit's CPU time
/// (BM_GmmFit_Canopy); the figures are in docs/benchmarks.md.
struct EmParams {
  int points_per_component = 50;      ///< K = ceil(N / this), >= 1.
  int max_components = 12;            ///< K_max, >= 1.
  int kmeans_iterations = 0;          ///< Lloyd iterations after k-means++ seeding, >= 0.
  int max_iterations = 20;            ///< EM iteration cap, >= 1.
  double relative_tolerance = 1e-3;   ///< Stop when |dL| <= tol * |L| (L = mean log-lik.), >= 0.
  double covariance_ridge = 1e-4;     ///< Added to each covariance's diagonal, m^2, > 0.
  double min_component_mass = 1e-6;   ///< Components with less responsibility mass (points)
                                      ///< keep their previous mean/covariance, > 0.
  void Validate() const;              ///< Throws std::invalid_argument naming the bad field.
};

/// One weighted 3-D Gaussian (frame W, m and m^2).
struct Gaussian3 {
  double weight = 1.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

/// Gaussian mixture model, Eq. (1), Peng et al.
struct Gmm {
  std::vector<Gaussian3> components;
  /// log p(p_W) under the mixture (log-sum-exp). Throws std::invalid_argument when empty or a
  /// covariance is not SPD.
  double LogDensity(const Eigen::Vector3d& p_W) const;
  /// Mean over points of LogDensity. Throws std::invalid_argument when points is empty.
  double MeanLogLikelihood(std::span<const Eigen::Vector3d> points_W) const;
};

/// Outcome of FitGmm.
struct EmResult {
  Gmm gmm;
  int iterations = 0;            ///< EM iterations run (E + M steps).
  bool converged = false;        ///< Stopped on relative_tolerance rather than the cap.
  /// Mean log-likelihood per point after initialisation (index 0) and after each iteration.
  std::vector<double> mean_log_likelihood;
};

/// Number of components for n points: ceil(n / points_per_component) clamped to
/// [1, min(max_components, n)].
int NumComponents(int num_points, const EmParams& params);

/// Fits a full-covariance GMM to `points` by EM, Eqs. (2)-(3), Peng et al. Initialisation: the
/// centres are chosen by k-means++ with draws from `rng` and refined by kmeans_iterations Lloyd
/// steps; each cluster's weight, mean and covariance (+ ridge) start the iteration.
/// Throws std::invalid_argument on empty points, non-finite points, bad params or null rng.
EmResult FitGmm(std::span<const Eigen::Vector3d> points, const EmParams& params,
                canopy::Rng* rng);

}  // namespace canopy::planner::mapping
