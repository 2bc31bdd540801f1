#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace canopy::planner::mapping {

/// 3-D DDA (Amanatides & Woo 1987) over the cells of edge `resolution` (m) that the segment
/// start -> end crosses, in order, from the cell containing `start` to the one containing `end`
/// (both included). Cells are global integer indices floor(p / resolution). The walk takes
/// exactly |dx| + |dy| + |dz| steps between the two end cells, so it always terminates in the
/// end cell even when rounding makes two crossings tie.
class CellWalk {
 public:
  CellWalk(const Eigen::Vector3d& start, const Eigen::Vector3d& end, double resolution) {
    const Eigen::Vector3d a = start / resolution;
    const Eigen::Vector3d b = end / resolution;
    const Eigen::Vector3d d = b - a;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      cell_[i] = static_cast<int>(std::floor(a[i]));
      last_[i] = static_cast<int>(std::floor(b[i]));
      remaining_[i] = std::abs(last_[i] - cell_[i]);
      if (d[i] > 0.0) {
        step_[i] = 1;
        t_delta_[i] = 1.0 / d[i];
        t_max_[i] = (cell_[i] + 1.0 - a[i]) * t_delta_[i];
      } else if (d[i] < 0.0) {
        step_[i] = -1;
        t_delta_[i] = -1.0 / d[i];
        t_max_[i] = (a[i] - cell_[i]) * t_delta_[i];
      } else {
        step_[i] = 0;
        t_delta_[i] = kInf;
        t_max_[i] = kInf;
      }
    }
    steps_left_ = remaining_[0] + remaining_[1] + remaining_[2];
  }

  /// The current cell (the start cell before the first Step).
  const Eigen::Vector3i& cell() const { return cell_; }
  /// The cell containing `end`, where the walk stops.
  const Eigen::Vector3i& last() const { return last_; }
  /// +1 or -1: the direction of every step along `axis` (0 when the segment has no extent there).
  int step(int axis) const { return step_[axis]; }
  bool done() const { return steps_left_ == 0; }
  /// Steps left along `axis`; the parameter (along start -> end, in [0, 1]) of the next
  /// crossing along it, and the parameter between two crossings.
  int remaining(int axis) const { return remaining_[axis]; }
  double t_max(int axis) const { return t_max_[axis]; }
  double t_delta(int axis) const { return t_delta_[axis]; }

  /// Moves to the next cell (done() must be false); returns the axis it stepped along.
  int Step() {
    int axis = -1;
    double best = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (remaining_[i] > 0 && (axis < 0 || t_max_[i] < best)) {
        axis = i;
        best = t_max_[i];
      }
    }
    cell_[axis] += step_[axis];
    t_max_[axis] += t_delta_[axis];
    --remaining_[axis];
    --steps_left_;
    return axis;
  }

 private:
  Eigen::Vector3i cell_;
  Eigen::Vector3i last_;
  int step_[3];
  int remaining_[3];
  int steps_left_ = 0;
  double t_max_[3];
  double t_delta_[3];
};

/// Calls visit(cell) for every cell of the CellWalk from start to end, in order.
template <class Visitor>
void TraverseCells(const Eigen::Vector3d& start, const Eigen::Vector3d& end, double resolution,
                   Visitor&& visit) {
  CellWalk walk(start, end, resolution);
  visit(walk.cell());
  while (!walk.done()) {
    walk.Step();
    visit(walk.cell());
  }
}

}  // namespace canopy::planner::mapping
