#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace canopy::planner::mapping {

/// 3-D DDA (Amanatides & Woo 1987): calls visit(cell) for every cell of edge `resolution` (m)
/// that the segment start -> end crosses, in order, from the cell containing `start` to the
/// one containing `end` (both included). Cells are global integer indices floor(p / resolution).
/// The walk takes exactly |dx| + |dy| + |dz| steps between the two end cells, so it always
/// terminates in the end cell even when rounding makes two crossings tie.
template <class Visitor>
void TraverseCells(const Eigen::Vector3d& start, const Eigen::Vector3d& end, double resolution,
                   Visitor&& visit) {
  const Eigen::Vector3d a = start / resolution;
  const Eigen::Vector3d b = end / resolution;
  const Eigen::Vector3d d = b - a;
  Eigen::Vector3i cell(static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y())),
                       static_cast<int>(std::floor(a.z())));
  const Eigen::Vector3i last(static_cast<int>(std::floor(b.x())),
                             static_cast<int>(std::floor(b.y())),
                             static_cast<int>(std::floor(b.z())));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int step[3];
  int remaining[3];
  double t_max[3];
  double t_delta[3];
  for (int i = 0; i < 3; ++i) {
    remaining[i] = std::abs(last[i] - cell[i]);
    if (d[i] > 0.0) {
      step[i] = 1;
      t_delta[i] = 1.0 / d[i];
      t_max[i] = (cell[i] + 1.0 - a[i]) * t_delta[i];
    } else if (d[i] < 0.0) {
      step[i] = -1;
      t_delta[i] = -1.0 / d[i];
      t_max[i] = (a[i] - cell[i]) * t_delta[i];
    } else {
      step[i] = 0;
      t_delta[i] = kInf;
      t_max[i] = kInf;
    }
  }
  visit(cell);
  while (remaining[0] + remaining[1] + remaining[2] > 0) {
    int axis = -1;
    double best = kInf;
    for (int i = 0; i < 3; ++i) {
      if (remaining[i] > 0 && (axis < 0 || t_max[i] < best)) {
        axis = i;
        best = t_max[i];
      }
    }
    cell[axis] += step[axis];
    t_max[axis] += t_delta[axis];
    --remaining[axis];
    visit(cell);
  }
}

}  // namespace canopy::planner::mapping
