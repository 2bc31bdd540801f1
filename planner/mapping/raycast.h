#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <type_traits>

namespace canopy::planner::mapping {

namespace internal {
/// Calls visit(x, y, z, steps_left, axis, step); false when a bool-returning visit said stop.
template <class Visit>
[[gnu::always_inline]] inline bool VisitCell(Visit& visit, int x, int y, int z, int steps_left,
                                             int axis, int step) {
  if constexpr (std::is_same_v<decltype(visit(x, y, z, steps_left, axis, step)), bool>) {
    return visit(x, y, z, steps_left, axis, step);
  } else {
    visit(x, y, z, steps_left, axis, step);
    return true;
  }
}
}  // namespace internal

/// 3-D DDA (Amanatides & Woo 1987) over the cells of edge `resolution` (m) that the segment
/// start -> end crosses, in order, from the cell containing `start` to the one containing `end`
/// (both included). Cells are global integer indices floor(p / resolution). Calls
/// visit(x, y, z, steps_left, axis, step) per cell: its index, the steps still to go (0 at the
/// end cell), and the axis (0, 1, 2) and direction (+-1) of the step that reached it (-1 and 0
/// for the start cell). Each step goes along the axis of the nearest crossing among those with
/// steps left, the lowest axis on a tie, so the walk takes exactly |dx| + |dy| + |dz| steps
/// between the two end cells and always terminates in the end cell, even when rounding makes
/// two crossings tie. The state is in locals (the step is a few cycles; an array indexed by the
/// axis would add a chain of stores and reloads per cell), and `visit` is expanded at each of the
/// three step sites with a constant axis. A `visit` that returns bool stops the walk by
/// returning false.
template <class Visit>
[[gnu::always_inline]] inline void WalkCells(const Eigen::Vector3d& start,
                                             const Eigen::Vector3d& end, double resolution,
                                             Visit&& visit) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d a = start / resolution;
  const Eigen::Vector3d b = end / resolution;
  const Eigen::Vector3d d = b - a;
  int cell[3];
  int step[3];
  int remaining[3];
  double t_max[3];
  double t_delta[3];
  for (int i = 0; i < 3; ++i) {
    cell[i] = static_cast<int>(std::floor(a[i]));
    remaining[i] = std::abs(static_cast<int>(std::floor(b[i])) - cell[i]);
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
  int x = cell[0], y = cell[1], z = cell[2];
  int rx = remaining[0], ry = remaining[1], rz = remaining[2];
  // An axis without steps left crosses at +inf.
  double tx = rx > 0 ? t_max[0] : kInf;
  double ty = ry > 0 ? t_max[1] : kInf;
  double tz = rz > 0 ? t_max[2] : kInf;
  const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
  const int step_x = step[0], step_y = step[1], step_z = step[2];
  int left = rx + ry + rz;
  // The walk's state goes by value (a lambda capturing it by reference, if not inlined, would
  // keep it in memory).
  if (!internal::VisitCell(visit, x, y, z, left, -1, 0)) return;
  while (left > 0) {
    --left;
    if (tx <= ty && tx <= tz) {
      x += step_x;
      tx = --rx > 0 ? tx + dx : kInf;
      if (!internal::VisitCell(visit, x, y, z, left, 0, step_x)) return;
    } else if (ty <= tz) {
      y += step_y;
      ty = --ry > 0 ? ty + dy : kInf;
      if (!internal::VisitCell(visit, x, y, z, left, 1, step_y)) return;
    } else {
      z += step_z;
      tz = --rz > 0 ? tz + dz : kInf;
      if (!internal::VisitCell(visit, x, y, z, left, 2, step_z)) return;
    }
  }
}

/// Calls visit(cell) for every cell of WalkCells from start to end, in order.
template <class Visitor>
void TraverseCells(const Eigen::Vector3d& start, const Eigen::Vector3d& end, double resolution,
                   Visitor&& visit) {
  WalkCells(start, end, resolution,
            [&](int x, int y, int z, int, int, int) { visit(Eigen::Vector3i(x, y, z)); });
}

}  // namespace canopy::planner::mapping
