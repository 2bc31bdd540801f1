#include "planner/mapping/resample.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "common/check.h"
#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

// Samples along a component's thinnest axis are drawn from N(0, 1) truncated to this, in its
// standard deviations.
constexpr double kThinAxisTruncation = 1.0;

}  // namespace

std::vector<Eigen::Vector3d> ResampleMessage(const MapMessage& message) {
  canopy::Rng rng = canopy::Rng::ForStream(message.sender, message.sequence);
  const Gmm gmm = ToGmm(message);
  std::vector<std::int64_t> counts(gmm.components.size());
  std::int64_t total = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    counts[k] = std::llround(gmm.components[k].weight * static_cast<double>(message.point_count));
    total += counts[k];
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(total));
  for (std::size_t k = 0; k < counts.size(); ++k) {
    const Gaussian3& g = gmm.components[k];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(g.covariance);
    CANOPY_REQUIRE(eig.info() == Eigen::Success && eig.eigenvalues()(0) > 0.0,
                   "component " << k << " covariance is not SPD");
    // Columns: the principal axes scaled by their standard deviations, thinnest first.
    const Eigen::Matrix3d axes =
        eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal();
    for (std::int64_t i = 0; i < counts[k]; ++i) {
      // The thinnest axis is the patch's depth: a surface has none, and samples a full normal
      // spread in front of it would close the gaps between trunks.
      double z0 = rng.Normal();
      while (std::abs(z0) > kThinAxisTruncation) z0 = rng.Normal();
      const double z1 = rng.Normal();
      const double z2 = rng.Normal();
      out.push_back(g.mean + axes * Eigen::Vector3d(z0, z1, z2));
    }
  }
  return out;
}

}  // namespace canopy::planner::mapping
