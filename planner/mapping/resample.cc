#include "planner/mapping/resample.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "common/check.h"
#include "common/random.h"

namespace canopy::planner::mapping {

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
    Eigen::LLT<Eigen::Matrix3d> llt(g.covariance);
    CANOPY_REQUIRE(llt.info() == Eigen::Success, "component " << k << " covariance is not SPD");
    const Eigen::Matrix3d l = llt.matrixL();
    for (std::int64_t i = 0; i < counts[k]; ++i) {
      const double z0 = rng.Normal();
      const double z1 = rng.Normal();
      const double z2 = rng.Normal();
      out.push_back(g.mean + l * Eigen::Vector3d(z0, z1, z2));
    }
  }
  return out;
}

}  // namespace canopy::planner::mapping
