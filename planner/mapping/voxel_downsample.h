#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

namespace canopy::planner::mapping {

/// Voxel-grid downsampling: the points falling into each cube of edge `voxel_size` (m, > 0,
/// cubes aligned with the W origin) are replaced by their centroid. The output is ordered by
/// voxel index (z, then y, then x, ascending), so it does not depend on the input order of
/// points in different voxels; within a voxel the sum runs in input order. Frame: whatever the
/// input is in (W in Canopy). Throws std::invalid_argument on a bad voxel size, a non-finite
/// point or a point more than 2^20 voxels from the origin.
std::vector<Eigen::Vector3d> VoxelDownsample(std::span<const Eigen::Vector3d> points,
                                             double voxel_size);

}  // namespace canopy::planner::mapping
