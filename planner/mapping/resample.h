#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/mapping/map_message.h"

namespace canopy::planner::mapping {

/// Rebuilds a point cloud from a GMM message (PAPER.md sec. 1): component k contributes
/// round(weight_k x point_count) samples mean_k + L_k z, z ~ N(0, I), L_k the Cholesky factor
/// of covariance_k, in component order. The generator is canopy::Rng::ForStream(sender,
/// sequence) and the float32 values are used as received, so every receiver (and the sender)
/// rebuilds bit-identical samples. Frame W, m. Throws std::invalid_argument when a covariance is
/// not SPD (ParseMapMessage never returns such a message).
std::vector<Eigen::Vector3d> ResampleMessage(const MapMessage& message);

}  // namespace canopy::planner::mapping
