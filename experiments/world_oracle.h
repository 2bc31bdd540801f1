#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/map_interfaces.h"
#include "world_gen/world_description.h"

namespace canopy::experiments {

/// The true occupancy of a generated world (mapping.oracle): a cell is occupied when it meets a
/// trunk or the ground, as a sensed surface marks the cells it passes through (a box: when
/// its centre lies within the box grown by half a cell diagonal). Holds a copy of the
/// description.
class WorldOccupancyOracle : public planner::OccupancyOracle {
 public:
  explicit WorldOccupancyOracle(world_gen::WorldDescription world);
  std::vector<Eigen::Vector3i> OccupiedCells(const Eigen::Vector3i& min_cell,
                                             const Eigen::Vector3i& max_cell,
                                             double resolution) const override;

 private:
  world_gen::WorldDescription world_;
};

}  // namespace canopy::experiments
