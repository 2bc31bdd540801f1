#include "planner/formation/astar_front_end.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::planner::formation {
namespace {

void RequireParam(bool ok, const char* field, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("FrontEndParams::Validate: ") + field + " = " +
                                std::to_string(value));
  }
}

// The search grid over the known map at a fixed height, with lazily cached clearances.
class SearchGrid {
 public:
  SearchGrid(const DistanceField& map, const Eigen::Vector3d& start_W,
             const Eigen::Vector3d& goal_W, double inflation, const FrontEndParams& params)
      : map_(map),
        start_(start_W),
        goal_(goal_W),
        inflation_(inflation),
        params_(params),
        start_blocked_(map.Distance(start_W) <= 0.0) {
    min_ = map.MapMin().head<2>().array() + params.boundary_margin;
    const Eigen::Vector2d max = map.MapMax().head<2>().array() - params.boundary_margin;
    nx_ = std::max(1, static_cast<int>(std::floor((max.x() - min_.x()) / params.resolution)) + 1);
    ny_ = std::max(1, static_cast<int>(std::floor((max.y() - min_.y()) / params.resolution)) + 1);
    max_ = max;
    clearance_.assign(static_cast<size_t>(nx_) * ny_, std::numeric_limits<float>::quiet_NaN());
  }

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool InKnown(const Eigen::Vector2d& p) const {
    return (p.array() >= min_.array()).all() && (p.array() <= max_.array()).all();
  }
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const {
    return Eigen::Vector2i(
        std::clamp(static_cast<int>(std::lround((p.x() - min_.x()) / params_.resolution)), 0,
                   nx_ - 1),
        std::clamp(static_cast<int>(std::lround((p.y() - min_.y()) / params_.resolution)), 0,
                   ny_ - 1));
  }
  Eigen::Vector2d Center(int ix, int iy) const {
    return min_ + params_.resolution * Eigen::Vector2d(ix, iy);
  }
  Eigen::Vector3d Point3(const Eigen::Vector2d& xy) const {
    const double total = (goal_.head<2>() - start_.head<2>()).norm();
    const double frac = total > 1e-9 ? std::min(1.0, (xy - start_.head<2>()).norm() / total) : 1.0;
    return Eigen::Vector3d(xy.x(), xy.y(), start_.z() + frac * (goal_.z() - start_.z()));
  }
  // Near the start, any cell with positive clearance is free; when the start centre itself is
  // inside an obstacle (a trunk between the agents), any cell near the start is, so that the
  // centre path can leave it (the agents are not on the centre path).
  bool FreeAt(const Eigen::Vector2d& xy, double clearance) const {
    if (clearance >= inflation_) return true;
    if ((xy - start_.head<2>()).norm() > params_.start_escape_radius) return false;
    return clearance > 0.0 || start_blocked_;
  }
  bool FreeCell(int ix, int iy) {
    float& c = clearance_[static_cast<size_t>(iy) * nx_ + ix];
    if (std::isnan(c)) c = static_cast<float>(map_.Distance(Point3(Center(ix, iy))));
    return FreeAt(Center(ix, iy), c);
  }
  bool FreePoint(const Eigen::Vector2d& xy) const { return FreeAt(xy, map_.Distance(Point3(xy))); }
  bool LineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * params_.resolution))));
    for (int k = 0; k <= steps; ++k) {
      if (!FreePoint(a + (b - a) * (static_cast<double>(k) / steps))) return false;
    }
    return true;
  }

 private:
  const DistanceField& map_;
  Eigen::Vector3d start_;
  Eigen::Vector3d goal_;
  double inflation_;
  const FrontEndParams& params_;
  bool start_blocked_ = false;
  Eigen::Vector2d min_;
  Eigen::Vector2d max_;
  int nx_ = 1;
  int ny_ = 1;
  std::vector<float> clearance_;
};

struct OpenNode {
  double f;
  std::uint64_t order;
  int index;
  bool operator>(const OpenNode& o) const { return f > o.f || (f == o.f && order > o.order); }
};

}  // namespace

void FrontEndParams::Validate() const {
  RequireParam(resolution > 0.0, "resolution", resolution);
  RequireParam(shrink_scale > 0.0 && shrink_scale <= 1.0, "shrink_scale", shrink_scale);
  RequireParam(safety_margin >= 0.0, "safety_margin", safety_margin);
  RequireParam(boundary_margin >= 0.0, "boundary_margin", boundary_margin);
  RequireParam(start_escape_radius >= 0.0, "start_escape_radius", start_escape_radius);
  RequireParam(heuristic_weight >= 1.0, "heuristic_weight", heuristic_weight);
  RequireParam(max_expansions > 0, "max_expansions", max_expansions);
  RequireParam(max_path_length > 0.0, "max_path_length", max_path_length);
  RequireParam(boundary_cone_cos >= -1.0 && boundary_cone_cos <= 1.0, "boundary_cone_cos",
               boundary_cone_cos);
  RequireParam(end_slot_clearance >= 0.0, "end_slot_clearance", end_slot_clearance);
}

const char* ToString(FrontEndStatus status) {
  switch (status) {
    case FrontEndStatus::kOk:
      return "ok";
    case FrontEndStatus::kStartInCollision:
      return "start_in_collision";
    case FrontEndStatus::kStartOutsideMap:
      return "start_outside_map";
    case FrontEndStatus::kGoalInCollision:
      return "goal_in_collision";
    case FrontEndStatus::kNoPath:
      return "no_path";
    case FrontEndStatus::kExpansionLimit:
      return "expansion_limit";
  }
  return "unknown";
}

void FindCenterPath(const DistanceField& map, const Eigen::Vector3d& start_W,
                    const Eigen::Vector3d& goal_W, double inflation, const FrontEndParams& params,
                    FrontEndResult* result) {
  params.Validate();
  CANOPY_REQUIRE(result != nullptr, "result is null");
  CANOPY_REQUIRE(start_W.allFinite() && goal_W.allFinite(), "start or goal not finite");
  *result = FrontEndResult{};
  result->inflation = inflation;
  SearchGrid grid(map, start_W, goal_W, inflation, params);
  const Eigen::Vector2d start_xy = start_W.head<2>();
  const Eigen::Vector2d goal_xy = goal_W.head<2>();
  if (!grid.InKnown(start_xy)) {
    result->status = FrontEndStatus::kStartOutsideMap;
    return;
  }
  // A centre inside an obstacle (a trunk between the agents) is still expanded; only its
  // neighbours must be free.
  const bool start_blocked = map.Distance(start_W) <= 0.0;
  const bool goal_known = grid.InKnown(goal_xy);
  const Eigen::Vector2i goal_cell = grid.CellOf(goal_xy);
  if (goal_known && !grid.FreeCell(goal_cell.x(), goal_cell.y())) {
    result->status = FrontEndStatus::kGoalInCollision;
    return;
  }
  const int nx = grid.nx();
  const int ny = grid.ny();
  const size_t num_cells = static_cast<size_t>(nx) * ny;
  std::vector<double> g(num_cells, std::numeric_limits<double>::infinity());
  std::vector<int> parent(num_cells, -1);
  std::vector<char> closed(num_cells, 0);
  std::priority_queue<OpenNode, std::vector<OpenNode>, std::greater<>> open;
  const Eigen::Vector2i s = grid.CellOf(start_xy);
  const int start_index = s.y() * nx + s.x();
  std::uint64_t order = 0;
  g[start_index] = 0.0;
  open.push({params.heuristic_weight * (grid.Center(s.x(), s.y()) - goal_xy).norm(), order++,
             start_index});
  int end_index = -1;
  int best_side = -1;
  double best_side_h = 0.0;
  const Eigen::Vector2d goal_dir = (goal_xy - start_xy).normalized();
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!open.empty()) {
    const OpenNode node = open.top();
    open.pop();
    if (closed[node.index]) continue;
    closed[node.index] = 1;
    ++result->num_expansions;
    const int ix = node.index % nx;
    const int iy = node.index / nx;
    const bool on_boundary = ix == 0 || iy == 0 || ix == nx - 1 || iy == ny - 1;
    if (goal_known && ix == goal_cell.x() && iy == goal_cell.y()) {
      end_index = node.index;
      break;
    }
    if (!goal_known && on_boundary && node.index != start_index) {
      // Only the boundary towards the goal ends the search at once; a side boundary reached
      // first is remembered in case nothing better is reachable.
      const Eigen::Vector2d d = grid.Center(ix, iy) - start_xy;
      const double h = (grid.Center(ix, iy) - goal_xy).norm();
      if (d.dot(goal_dir) >= params.boundary_cone_cos * d.norm()) {
        end_index = node.index;
        break;
      }
      if (best_side < 0 || h < best_side_h) {
        best_side = node.index;
        best_side_h = h;
      }
    }
    if (result->num_expansions >= params.max_expansions) {
      if (best_side >= 0) {
        end_index = best_side;
        break;
      }
      result->status = FrontEndStatus::kExpansionLimit;
      return;
    }
    for (int k = 0; k < 8; ++k) {
      const int jx = ix + kDx[k];
      const int jy = iy + kDy[k];
      if (jx < 0 || jy < 0 || jx >= nx || jy >= ny) continue;
      const int j = jy * nx + jx;
      if (closed[j] || !grid.FreeCell(jx, jy)) continue;
      const double step = (k < 4 ? 1.0 : std::sqrt(2.0)) * params.resolution;
      const double gj = g[node.index] + step;
      if (gj < g[j]) {
        g[j] = gj;
        parent[j] = node.index;
        open.push(
            {gj + params.heuristic_weight * (grid.Center(jx, jy) - goal_xy).norm(), order++, j});
      }
    }
  }
  if (end_index < 0) end_index = best_side;
  if (end_index < 0) {
    result->status = start_blocked ? FrontEndStatus::kStartInCollision : FrontEndStatus::kNoPath;
    return;
  }
  std::vector<Eigen::Vector2d> cells;
  for (int i = end_index; i >= 0; i = parent[i]) cells.push_back(grid.Center(i % nx, i / nx));
  std::reverse(cells.begin(), cells.end());
  cells.front() = start_xy;
  if (goal_known) cells.back() = goal_xy;
  bool cut = false;
  double length = 0.0;
  for (size_t k = 1; k < cells.size(); ++k) {
    const double step = (cells[k] - cells[k - 1]).norm();
    if (length + step > params.max_path_length) {
      const double f = (params.max_path_length - length) / step;
      cells[k] = cells[k - 1] + f * (cells[k] - cells[k - 1]);
      cells.resize(k + 1);
      cut = true;
      break;
    }
    length += step;
  }
  if (cells.size() == 1) cells.push_back(cells.front());
  for (const Eigen::Vector2d& c : cells) result->center_path.push_back(grid.Point3(c));
  // Line-of-sight pruning on the inflated map: from each kept point jump to the farthest
  // visible path point.
  size_t cur = 0;
  result->turning_points.push_back(result->center_path.front());
  while (cur + 1 < cells.size()) {
    size_t next = cur + 1;
    for (size_t k = cells.size() - 1; k > cur + 1; --k) {
      if (grid.LineOfSight(cells[cur], cells[k])) {
        next = k;
        break;
      }
    }
    result->turning_points.push_back(result->center_path[next]);
    cur = next;
  }
  result->reached_goal = goal_known && !cut;
  result->status = FrontEndStatus::kOk;
}

FrontEndResult PlanFrontEnd(const DistanceField& map, const Formation& formation,
                            const std::vector<Eigen::Vector3d>& agent_starts_W,
                            const Eigen::Vector3d& goal_W, const FrontEndParams& params) {
  formation.Validate();
  CANOPY_REQUIRE(static_cast<int>(agent_starts_W.size()) == formation.num_agents(),
                 "agent_starts_W has " << agent_starts_W.size() << " entries for "
                                       << formation.num_agents() << " agents");
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : agent_starts_W) center += p;
  center /= static_cast<double>(agent_starts_W.size());
  const double inflation = params.shrink_scale * FormationRadius(formation) + params.safety_margin;
  FrontEndParams search = params;
  search.boundary_margin += FormationRadius(formation);
  FrontEndResult result;
  FindCenterPath(map, center, goal_W, inflation, search, &result);
  if (result.status != FrontEndStatus::kOk) return result;
  PlaceAgentPaths(map, formation, agent_starts_W, params, &result);
  return result;
}

void PlaceAgentPaths(const DistanceField& map, const Formation& formation,
                     const std::vector<Eigen::Vector3d>& agent_starts_W,
                     const FrontEndParams& params, FrontEndResult* result_out) {
  formation.Validate();
  CANOPY_REQUIRE(result_out != nullptr && result_out->turning_points.size() >= 2,
                 "result needs >= 2 turning points");
  CANOPY_REQUIRE(static_cast<int>(agent_starts_W.size()) == formation.num_agents(),
                 "agent_starts_W has " << agent_starts_W.size() << " entries for "
                                       << formation.num_agents() << " agents");
  FrontEndResult& result = *result_out;
  const std::vector<Eigen::Vector3d>& tp = result.turning_points;
  const size_t num_tp = tp.size();
  auto heading = [](const Eigen::Vector3d& from, const Eigen::Vector3d& to, double fallback) {
    const Eigen::Vector2d d = (to - from).head<2>();
    return d.norm() > 1e-9 ? std::atan2(d.y(), d.x()) : fallback;
  };
  result.turning_yaws.assign(num_tp, 0.0);
  result.turning_scales.assign(num_tp, params.shrink_scale);
  result.turning_scales[0] = 1.0;
  for (size_t k = 1; k < num_tp; ++k) {
    const double in = heading(tp[k - 1], tp[k], result.turning_yaws[k - 1]);
    if (k + 1 < num_tp) {
      const double out = heading(tp[k], tp[k + 1], in);
      const Eigen::Vector2d bisector(std::cos(in) + std::cos(out), std::sin(in) + std::sin(out));
      result.turning_yaws[k] = bisector.norm() > 1e-9 ? std::atan2(bisector.y(), bisector.x()) : in;
    } else {
      result.turning_yaws[k] = in;
    }
  }
  {
    result.turning_yaws[0] = result.turning_yaws[1];
    // Full-size formation at the end when all its slots are clear.
    const std::vector<Eigen::Vector3d> full =
        PlaceFormation(formation, tp.back(), result.turning_yaws.back(), 1.0);
    bool clear = true;
    for (const Eigen::Vector3d& p : full) {
      clear = clear && map.InMap(p) && map.Distance(p) >= params.end_slot_clearance;
    }
    if (clear) result.turning_scales.back() = 1.0;
  }
  result.agent_paths.assign(agent_starts_W.size(), {});
  for (size_t i = 0; i < agent_starts_W.size(); ++i) {
    result.agent_paths[i].push_back(agent_starts_W[i]);
  }
  for (size_t k = 1; k < num_tp; ++k) {
    const std::vector<Eigen::Vector3d> slots =
        PlaceFormation(formation, tp[k], result.turning_yaws[k], result.turning_scales[k]);
    for (size_t i = 0; i < slots.size(); ++i) result.agent_paths[i].push_back(slots[i]);
  }
}

}  // namespace canopy::planner::formation
