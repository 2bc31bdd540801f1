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
             const Eigen::Vector3d& goal_W, double inflation, double preferred_inflation,
             const FrontEndParams& params)
      : map_(map),
        start_(start_W),
        goal_(goal_W),
        inflation_(inflation),
        preferred_(std::max(inflation, preferred_inflation)),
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
  bool FreeAt(const Eigen::Vector2d& xy, double clearance, double threshold) const {
    if (clearance >= threshold) return true;
    if ((xy - start_.head<2>()).norm() > params_.start_escape_radius) return false;
    return clearance > 0.0 || start_blocked_;
  }
  double CellClearance(int ix, int iy) {
    float& c = clearance_[static_cast<size_t>(iy) * nx_ + ix];
    if (std::isnan(c)) c = static_cast<float>(map_.Distance(Point3(Center(ix, iy))));
    return c;
  }
  bool FreeCell(int ix, int iy) { return FreeAt(Center(ix, iy), CellClearance(ix, iy), inflation_); }
  // Cost factor of a step into a cell: 1 at or above the preferred inflation, up to
  // 1 + narrow_cost at zero clearance.
  double StepFactor(int ix, int iy) {
    const double deficit = std::clamp((preferred_ - CellClearance(ix, iy)) / preferred_, 0.0, 1.0);
    const double factor = 1.0 + params_.narrow_cost * deficit;
    if (!near_prior_.empty() && near_prior_[static_cast<size_t>(iy) * nx_ + ix]) {
      return factor * (1.0 - params_.prior_discount);
    }
    return factor;
  }
  // Marks the cells within prior_radius of the polyline `path` (xy).
  void MarkPrior(const std::vector<Eigen::Vector3d>& path) {
    if (path.empty() || params_.prior_discount <= 0.0) return;
    near_prior_.assign(static_cast<size_t>(nx_) * ny_, 0);
    const int reach = static_cast<int>(std::ceil(params_.prior_radius / params_.resolution));
    const double r2 = params_.prior_radius * params_.prior_radius;
    auto mark = [&](const Eigen::Vector2d& p) {
      const Eigen::Vector2i c = CellOf(p);
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const int ix = c.x() + dx;
          const int iy = c.y() + dy;
          if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) continue;
          if ((Center(ix, iy) - p).squaredNorm() <= r2) {
            near_prior_[static_cast<size_t>(iy) * nx_ + ix] = 1;
          }
        }
      }
    };
    mark(path.front().head<2>());
    for (size_t k = 1; k < path.size(); ++k) {
      const Eigen::Vector2d a = path[k - 1].head<2>();
      const Eigen::Vector2d b = path[k].head<2>();
      const int steps = static_cast<int>(std::ceil((b - a).norm() / (0.5 * params_.resolution)));
      for (int i = 1; i <= steps; ++i) mark(a + (b - a) * (static_cast<double>(i) / steps));
    }
  }
  double PointClearance(const Eigen::Vector2d& xy) const { return map_.Distance(Point3(xy)); }
  // Free segment at clearance `threshold` (>= the hard inflation).
  bool LineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double threshold) const {
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * params_.resolution))));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
      if (!FreeAt(p, PointClearance(p), threshold)) return false;
    }
    return true;
  }
  double inflation() const { return inflation_; }
  double preferred() const { return preferred_; }

 private:
  const DistanceField& map_;
  Eigen::Vector3d start_;
  Eigen::Vector3d goal_;
  double inflation_;
  double preferred_;
  const FrontEndParams& params_;
  bool start_blocked_ = false;
  Eigen::Vector2d min_;
  Eigen::Vector2d max_;
  int nx_ = 1;
  int ny_ = 1;
  std::vector<float> clearance_;
  std::vector<char> near_prior_;  // empty: no prior path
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
  RequireParam(agent_clearance > 0.0, "agent_clearance", agent_clearance);
  RequireParam(narrow_cost >= 0.0, "narrow_cost", narrow_cost);
  RequireParam(waypoint_spacing > 0.0, "waypoint_spacing", waypoint_spacing);
  RequireParam(slot_clearance >= 0.0, "slot_clearance", slot_clearance);
  RequireParam(column_spacing > 0.0, "column_spacing", column_spacing);
  RequireParam(column_max_agents >= 1, "column_max_agents", column_max_agents);
  RequireParam(slot_separation >= 0.0, "slot_separation", slot_separation);
  RequireParam(squeeze_window >= 0.0, "squeeze_window", squeeze_window);
  RequireParam(prior_discount >= 0.0 && prior_discount < 1.0, "prior_discount", prior_discount);
  RequireParam(prior_radius >= 0.0, "prior_radius", prior_radius);
  RequireParam(detour_clearance >= 0.0 && std::isfinite(detour_clearance), "detour_clearance",
               detour_clearance);
  RequireParam(max_detour_ratio >= 0.0, "max_detour_ratio", max_detour_ratio);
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

double PreferredClearance(const Formation& formation, const FrontEndParams& params) {
  return FormationRadius(formation) + params.safety_margin;
}

namespace {

// What the A* over the search grid found: the cell it ends at (-1: none) and every expanded
// cell's parent.
struct CellSearch {
  int end_index = -1;
  bool expansion_limit = false;  ///< Stopped by max_expansions with no side boundary reached.
  std::vector<int> parent;
};

// A* from start_xy to the goal cell (goal_known) or to the window's boundary towards the goal
// (else the side boundary cell nearest the goal, if that is all it reaches).
// `grid` fills its clearance cache as cells are expanded.
CellSearch SearchCells(SearchGrid& grid, const Eigen::Vector2d& start_xy,
                       const Eigen::Vector2d& goal_xy, bool goal_known,
                       const Eigen::Vector2i& goal_cell, const FrontEndParams& params,
                       int* num_expansions) {
  const int nx = grid.nx();
  const int ny = grid.ny();
  const size_t num_cells = static_cast<size_t>(nx) * ny;
  CellSearch out;
  out.parent.assign(num_cells, -1);
  std::vector<double> g(num_cells, std::numeric_limits<double>::infinity());
  std::vector<char> closed(num_cells, 0);
  std::priority_queue<OpenNode, std::vector<OpenNode>, std::greater<>> open;
  const Eigen::Vector2i s = grid.CellOf(start_xy);
  const int start_index = s.y() * nx + s.x();
  std::uint64_t order = 0;
  g[start_index] = 0.0;
  open.push({params.heuristic_weight * (grid.Center(s.x(), s.y()) - goal_xy).norm(), order++,
             start_index});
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
    ++*num_expansions;
    const int ix = node.index % nx;
    const int iy = node.index / nx;
    const bool on_boundary = ix == 0 || iy == 0 || ix == nx - 1 || iy == ny - 1;
    if (goal_known && ix == goal_cell.x() && iy == goal_cell.y()) {
      out.end_index = node.index;
      return out;
    }
    if (!goal_known && on_boundary && node.index != start_index) {
      // Only the boundary towards the goal ends the search at once; a side boundary reached
      // first is remembered in case nothing better is reachable.
      const Eigen::Vector2d d = grid.Center(ix, iy) - start_xy;
      const double h = (grid.Center(ix, iy) - goal_xy).norm();
      if (d.dot(goal_dir) >= params.boundary_cone_cos * d.norm()) {
        out.end_index = node.index;
        return out;
      }
      if (best_side < 0 || h < best_side_h) {
        best_side = node.index;
        best_side_h = h;
      }
    }
    if (*num_expansions >= params.max_expansions) {
      out.end_index = best_side;
      out.expansion_limit = best_side < 0;
      return out;
    }
    for (int k = 0; k < 8; ++k) {
      const int jx = ix + kDx[k];
      const int jy = iy + kDy[k];
      if (jx < 0 || jy < 0 || jx >= nx || jy >= ny) continue;
      const int j = jy * nx + jx;
      if (closed[j] || !grid.FreeCell(jx, jy)) continue;
      const double step =
          (k < 4 ? 1.0 : std::sqrt(2.0)) * params.resolution * grid.StepFactor(jx, jy);
      const double gj = g[node.index] + step;
      if (gj < g[j]) {
        g[j] = gj;
        out.parent[j] = node.index;
        open.push(
            {gj + params.heuristic_weight * (grid.Center(jx, jy) - goal_xy).norm(), order++, j});
      }
    }
  }
  out.end_index = best_side;
  return out;
}

// Cuts the polyline after max_path_length (the receding horizon); whether it was cut.
bool CutToLength(double max_path_length, std::vector<Eigen::Vector2d>* cells) {
  double length = 0.0;
  for (size_t k = 1; k < cells->size(); ++k) {
    const double step = ((*cells)[k] - (*cells)[k - 1]).norm();
    if (length + step > max_path_length) {
      const double f = (max_path_length - length) / step;
      (*cells)[k] = (*cells)[k - 1] + f * ((*cells)[k] - (*cells)[k - 1]);
      cells->resize(k + 1);
      return true;
    }
    length += step;
  }
  return false;
}

// Line-of-sight pruning: from each kept point jump to the farthest path point it sees at the
// clearance of the stretch it replaces (capped at the preferred inflation), so a shortcut never
// runs through a narrower gap than the one the search chose. Returns the indices kept (first
// and last included).
std::vector<size_t> PruneByLineOfSight(const SearchGrid& grid,
                                       const std::vector<Eigen::Vector2d>& cells,
                                       double resolution) {
  std::vector<double> cell_clearance(cells.size());
  for (size_t k = 0; k < cells.size(); ++k) cell_clearance[k] = grid.PointClearance(cells[k]);
  std::vector<double> stretch_min(cells.size());  // min clearance over cells (cur, k]
  size_t cur = 0;
  std::vector<size_t> kept = {0};
  while (cur + 1 < cells.size()) {
    size_t next = cur + 1;
    stretch_min[cur] = grid.preferred();
    for (size_t k = cur + 1; k < cells.size(); ++k) {
      stretch_min[k] = std::min(stretch_min[k - 1], cell_clearance[k]);
    }
    for (size_t k = cells.size() - 1; k > cur + 1; --k) {
      // Half a cell of slack: the segment passes between cell centres.
      const double threshold = std::max(grid.inflation(), stretch_min[k] - 0.5 * resolution);
      if (grid.LineOfSight(cells[cur], cells[k], threshold)) {
        next = k;
        break;
      }
    }
    kept.push_back(next);
    cur = next;
  }
  return kept;
}

}  // namespace

void FindCenterPath(const DistanceField& map, const Eigen::Vector3d& start_W,
                    const Eigen::Vector3d& goal_W, double inflation, double preferred_inflation,
                    const FrontEndParams& params, FrontEndResult* result,
                    const std::vector<Eigen::Vector3d>* prior_path) {
  params.Validate();
  CANOPY_REQUIRE(result != nullptr, "result is null");
  CANOPY_REQUIRE(start_W.allFinite() && goal_W.allFinite(), "start or goal not finite");
  *result = FrontEndResult{};
  result->inflation = inflation;
  SearchGrid grid(map, start_W, goal_W, inflation, preferred_inflation, params);
  if (prior_path != nullptr) grid.MarkPrior(*prior_path);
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
  const CellSearch search = SearchCells(grid, start_xy, goal_xy, goal_known, goal_cell, params,
                                        &result->num_expansions);
  if (search.expansion_limit) {
    result->status = FrontEndStatus::kExpansionLimit;
    return;
  }
  if (search.end_index < 0) {
    result->status = start_blocked ? FrontEndStatus::kStartInCollision : FrontEndStatus::kNoPath;
    return;
  }
  const int nx = grid.nx();
  std::vector<Eigen::Vector2d> cells;
  for (int i = search.end_index; i >= 0; i = search.parent[static_cast<size_t>(i)]) {
    cells.push_back(grid.Center(i % nx, i / nx));
  }
  std::reverse(cells.begin(), cells.end());
  cells.front() = start_xy;
  if (goal_known) cells.back() = goal_xy;
  const bool cut = CutToLength(params.max_path_length, &cells);
  if (cells.size() == 1) cells.push_back(cells.front());
  for (const Eigen::Vector2d& c : cells) result->center_path.push_back(grid.Point3(c));
  for (const size_t k : PruneByLineOfSight(grid, cells, params.resolution)) {
    result->turning_points.push_back(result->center_path[k]);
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
  FrontEndParams search = params;
  search.boundary_margin += FormationRadius(formation);
  FrontEndResult result;
  FindCenterPath(map, center, goal_W, params.agent_clearance, PreferredClearance(formation, params),
                 search, &result);
  if (result.status != FrontEndStatus::kOk) return result;
  PlaceAgentPaths(map, formation, agent_starts_W, params, &result);
  return result;
}

namespace {

// A polyline parameterised by arc length, extended along its end tangents beyond both ends.
class ArcPath {
 public:
  explicit ArcPath(const std::vector<Eigen::Vector3d>& points) : points_(points) {
    arc_.push_back(0.0);
    for (size_t k = 1; k < points_.size(); ++k) {
      arc_.push_back(arc_.back() + (points_[k] - points_[k - 1]).head<2>().norm());
    }
  }
  double length() const { return arc_.back(); }
  double ArcAt(size_t k) const { return arc_[k]; }
  Eigen::Vector3d At(double sigma) const {
    const size_t k = Segment(sigma);
    const double len = arc_[k + 1] - arc_[k];
    const Eigen::Vector3d d = SegmentDirection(k);
    if (len <= 1e-12) return points_[k] + (sigma - arc_[k]) * d;
    return points_[k] + (sigma - arc_[k]) / len * (points_[k + 1] - points_[k]);
  }
  // Heading of the path over [sigma - h, sigma + h] (smooths the corners).
  double Heading(double sigma, double fallback) const {
    constexpr double kHalfWindow = 0.5;
    const Eigen::Vector2d d = (At(sigma + kHalfWindow) - At(sigma - kHalfWindow)).head<2>();
    return d.norm() > 1e-9 ? std::atan2(d.y(), d.x()) : fallback;
  }

 private:
  size_t Segment(double sigma) const {
    size_t k = 0;
    while (k + 2 < points_.size() && sigma > arc_[k + 1]) ++k;
    return k;
  }
  // Unit xy direction of segment k (for the extensions); zero for a degenerate path.
  Eigen::Vector3d SegmentDirection(size_t k) const {
    const Eigen::Vector3d d = points_[k + 1] - points_[k];
    const double n = d.head<2>().norm();
    return n > 1e-12 ? Eigen::Vector3d(d.x() / n, d.y() / n, 0.0) : Eigen::Vector3d::Zero();
  }
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> arc_;
};

// Smallest obstacle distance along the segment a-b, sampled every half cell.
double SegmentClearance(const DistanceField& map, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, double resolution) {
  const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.5 * resolution))));
  double c = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= steps; ++k) {
    c = std::min(c, map.Distance(a + (b - a) * (static_cast<double>(k) / steps)));
  }
  return c;
}

double PolylineLength(const std::vector<Eigen::Vector3d>& points) {
  double length = 0.0;
  for (size_t k = 1; k < points.size(); ++k) length += (points[k] - points[k - 1]).norm();
  return length;
}

// The polyline cut into exactly `pieces` straight pieces (>= its own count): a straight segment
// evenly, a detour by halving its longest piece until there are enough (its corners stay).
std::vector<Eigen::Vector3d> SplitInto(std::vector<Eigen::Vector3d> points, int pieces) {
  if (points.size() == 2) {
    std::vector<Eigen::Vector3d> out;
    for (int j = 0; j <= pieces; ++j) {
      out.push_back(points[0] + (points[1] - points[0]) * (static_cast<double>(j) / pieces));
    }
    return out;
  }
  while (static_cast<int>(points.size()) - 1 < pieces) {
    size_t longest = 0;
    for (size_t k = 1; k + 1 < points.size(); ++k) {
      if ((points[k + 1] - points[k]).squaredNorm() >
          (points[longest + 1] - points[longest]).squaredNorm()) {
        longest = k;
      }
    }
    points.insert(points.begin() + static_cast<std::ptrdiff_t>(longest) + 1,
                  0.5 * (points[longest] + points[longest + 1]));
  }
  return points;
}

// A* route of one agent's leg a -> b around what blocks it (FindCenterPath from a to b at
// `inflation`): its corners, a first and b last; empty when there is none short enough.
std::vector<Eigen::Vector3d> LegDetour(const DistanceField& map, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, double inflation,
                                       const FrontEndParams& params) {
  // Unlike the centre's search from the formation's start, the route must keep its clearance
  // right from the leg's start (it may be a slot in a gap): no escape radius beyond one cell.
  FrontEndParams search = params;
  search.start_escape_radius = std::min(params.start_escape_radius, params.resolution);
  FrontEndResult route;
  FindCenterPath(map, a, b, inflation, params.agent_clearance + params.safety_margin, search,
                 &route);
  if (route.status != FrontEndStatus::kOk || !route.reached_goal ||
      route.turning_points.size() < 2) {
    return {};
  }
  std::vector<Eigen::Vector3d> corners = route.turning_points;
  corners.front() = a;
  corners.back() = b;
  if (PolylineLength(corners) > params.max_detour_ratio * (b - a).norm() + 1.0) return {};
  return corners;
}

}  // namespace

bool RouteBlockedLegs(const DistanceField& map, const FrontEndParams& params,
                      FrontEndResult* result) {
  params.Validate();
  CANOPY_REQUIRE(result != nullptr, "result is null");
  FrontEndResult& r = *result;
  CANOPY_REQUIRE(!r.waypoints.empty() && r.waypoint_yaws.size() == r.waypoints.size() &&
                     r.waypoint_scales.size() == r.waypoints.size() &&
                     r.waypoint_squeezes.size() == r.waypoints.size(),
                 "result holds no placement");
  for (const auto& path : r.agent_paths) {
    CANOPY_REQUIRE(path.size() == r.waypoints.size(), "agent path and waypoints differ in size");
  }
  if (!(params.max_detour_ratio > 0.0)) return false;
  bool routed = false;
  const size_t num_agents = r.agent_paths.size();
  for (size_t k = r.waypoints.size() - 1; k >= 1; --k) {
    std::vector<std::vector<Eigen::Vector3d>> legs(num_agents);
    int pieces = 1;
    for (size_t i = 0; i < num_agents; ++i) {
      const Eigen::Vector3d& a = r.agent_paths[i][k - 1];
      const Eigen::Vector3d& b = r.agent_paths[i][k];
      legs[i] = {a, b};
      const double ends = std::min(map.Distance(a), map.Distance(b));
      const double threshold = std::min(params.agent_clearance, ends);
      if (!(threshold > 0.0) ||
          SegmentClearance(map, a, b, params.resolution) >= params.detour_clearance) {
        continue;
      }
      std::vector<Eigen::Vector3d> detour = LegDetour(map, a, b, threshold, params);
      if (detour.empty()) continue;
      pieces = std::max(pieces, static_cast<int>(detour.size()) - 1);
      legs[i] = std::move(detour);
    }
    if (pieces == 1) continue;
    routed = true;
    const auto at = static_cast<std::ptrdiff_t>(k);
    for (size_t i = 0; i < num_agents; ++i) {
      const std::vector<Eigen::Vector3d> split = SplitInto(legs[i], pieces);
      r.agent_paths[i].insert(r.agent_paths[i].begin() + at, split.begin() + 1, split.end() - 1);
    }
    std::vector<Eigen::Vector3d> centre;
    std::vector<double> yaws, scales, squeezes;
    for (int j = 1; j < pieces; ++j) {
      const double f = static_cast<double>(j) / pieces;
      centre.push_back(r.waypoints[k - 1] + f * (r.waypoints[k] - r.waypoints[k - 1]));
      yaws.push_back(r.waypoint_yaws[k]);
      scales.push_back((1.0 - f) * r.waypoint_scales[k - 1] + f * r.waypoint_scales[k]);
      squeezes.push_back(std::min(r.waypoint_squeezes[k - 1], r.waypoint_squeezes[k]));
    }
    r.waypoints.insert(r.waypoints.begin() + at, centre.begin(), centre.end());
    r.waypoint_yaws.insert(r.waypoint_yaws.begin() + at, yaws.begin(), yaws.end());
    r.waypoint_scales.insert(r.waypoint_scales.begin() + at, scales.begin(), scales.end());
    r.waypoint_squeezes.insert(r.waypoint_squeezes.begin() + at, squeezes.begin(), squeezes.end());
  }
  return routed;
}

namespace {

// Waypoints along the turning points: every turning point, each segment cut into pieces of at
// most `spacing`. Returns each waypoint's arc length along `path` (first: 0).
std::vector<double> PlaceWaypoints(const ArcPath& path, const std::vector<Eigen::Vector3d>& tp,
                                   double spacing, std::vector<Eigen::Vector3d>* waypoints) {
  std::vector<double> sigma = {0.0};
  *waypoints = {tp.front()};
  for (size_t k = 0; k + 1 < tp.size(); ++k) {
    const double len = path.ArcAt(k + 1) - path.ArcAt(k);
    const int pieces = std::max(1, static_cast<int>(std::ceil(len / spacing - 1e-9)));
    for (int j = 1; j <= pieces; ++j) {
      const double f = static_cast<double>(j) / pieces;
      sigma.push_back(path.ArcAt(k) + f * len);
      waypoints->push_back(tp[k] + f * (tp[k + 1] - tp[k]));
    }
  }
  return sigma;
}

// Each agent's place in the column, as offsets along the path and sideways (left positive).
// The agents are ranked front to back along the first leg (heading `first_yaw`) by their start
// positions (ties: the left one first, then the lower index); with num_files > 1 files side by
// side, column_spacing apart, each rank of files takes the next agents of that order, left to
// right by their start positions. So agents never swap places inside the column, and a large
// swarm forms a short column of several files instead of a single file longer than its
// planning horizon.
struct ColumnPlaces {
  std::vector<double> along;
  std::vector<double> lateral;
  int num_files = 1;
  int num_ranks = 1;  ///< Agents one behind the other in a file (the first files' count).
};

ColumnPlaces ColumnOffsets(const std::vector<Eigen::Vector3d>& agent_starts_W, double first_yaw,
                           double column_spacing, int num_files) {
  const int num_agents = static_cast<int>(agent_starts_W.size());
  const Eigen::Vector2d forward(std::cos(first_yaw), std::sin(first_yaw));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  std::vector<int> order(num_agents);
  for (int i = 0; i < num_agents; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const Eigen::Vector2d pa = agent_starts_W[a].head<2>();
    const Eigen::Vector2d pb = agent_starts_W[b].head<2>();
    const double fa = pa.dot(forward), fb = pb.dot(forward);
    if (std::abs(fa - fb) > 1e-6) return fa > fb;
    return pa.dot(left) > pb.dot(left) + 1e-6;
  });
  ColumnPlaces c;
  c.along.assign(num_agents, 0.0);
  c.lateral.assign(num_agents, 0.0);
  c.num_files = std::clamp(num_files, 1, std::max(1, num_agents));
  c.num_ranks = (num_agents + c.num_files - 1) / c.num_files;
  if (c.num_files == 1) {
    for (int r = 0; r < num_agents; ++r) {
      c.along[order[r]] = (0.5 * (num_agents - 1) - r) * column_spacing;
    }
    return c;
  }
  const int files = c.num_files;
  for (int rank = 0; rank < c.num_ranks; ++rank) {
    const int first = rank * files;
    const int count = std::min(files, num_agents - first);
    std::stable_sort(order.begin() + first, order.begin() + first + count, [&](int a, int b) {
      return agent_starts_W[a].head<2>().dot(left) > agent_starts_W[b].head<2>().dot(left);
    });
    for (int f = 0; f < count; ++f) {
      const int i = order[first + f];
      c.along[i] = (0.5 * (c.num_ranks - 1) - rank) * column_spacing;
      c.lateral[i] = (0.5 * (count - 1) - f) * column_spacing;
    }
  }
  return c;
}

// How many files side by side PlaceAgentPaths may string a swarm into: one while a single file
// fits the horizon (at most floor(max_path_length / column_spacing) + 1 agents), else from
// `fewest` (every file within the horizon, so at least 2) to `most`, the larger of that and
// ceil(N / column_max_agents).
struct FileCounts {
  int fewest = 1;
  int most = 1;
};

FileCounts CountFiles(int num_agents, const FrontEndParams& params) {
  const double longest = std::floor(params.max_path_length / params.column_spacing) + 1.0;
  FileCounts c;
  if (num_agents > longest) {
    c.fewest = static_cast<int>(std::ceil(num_agents / longest));
    c.most =
        std::max(c.fewest, (num_agents + params.column_max_agents - 1) / params.column_max_agents);
  }
  return c;
}

// Smallest scale at which the formation's slots keep slot_separation apart (at least
// shrink_scale, at most 1).
double MinSlotScale(const Formation& formation, const FrontEndParams& params) {
  const int num_agents = formation.num_agents();
  double closest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num_agents; ++i) {
    for (int j = i + 1; j < num_agents; ++j) {
      closest = std::min(closest, (formation.points_ref[i] - formation.points_ref[j]).norm());
    }
  }
  return std::isfinite(closest) && closest > 0.0
             ? std::clamp(params.slot_separation / closest, params.shrink_scale, 1.0)
             : params.shrink_scale;
}

}  // namespace

void PlaceAgentPaths(const DistanceField& map, const Formation& formation,
                     const std::vector<Eigen::Vector3d>& agent_starts_W,
                     const FrontEndParams& params, FrontEndResult* result_out) {
  formation.Validate();
  params.Validate();
  CANOPY_REQUIRE(result_out != nullptr && result_out->turning_points.size() >= 2,
                 "result needs >= 2 turning points");
  CANOPY_REQUIRE(static_cast<int>(agent_starts_W.size()) == formation.num_agents(),
                 "agent_starts_W has " << agent_starts_W.size() << " entries for "
                                       << formation.num_agents() << " agents");
  FrontEndResult& result = *result_out;
  const std::vector<Eigen::Vector3d>& tp = result.turning_points;
  const ArcPath path(tp);
  const int num_agents = formation.num_agents();

  const std::vector<double> sigma = PlaceWaypoints(path, tp, params.waypoint_spacing,
                                                   &result.waypoints);
  const size_t num_wp = result.waypoints.size();

  // Centre clearance along the path, sampled at the search resolution.
  const double length = path.length();
  const int num_samples = std::max(1, static_cast<int>(std::ceil(length / params.resolution)));
  std::vector<double> clearance(num_samples + 1);
  for (int k = 0; k <= num_samples; ++k) {
    clearance[k] = map.Distance(path.At(length * k / num_samples));
  }
  auto window_clearance = [&](double s, double window) {
    double c = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= num_samples; ++k) {
      if (std::abs(length * k / num_samples - s) <= window) c = std::min(c, clearance[k]);
    }
    return c;
  };

  const double first_yaw = path.Heading(0.5, 0.0);
  // One file while it fits the horizon, else as many files as fit the tightest room along this
  // path (half-width (F - 1) column_spacing / 2 within it), within CountFiles' range.
  const FileCounts counts = CountFiles(num_agents, params);
  int num_files = 1;
  if (counts.fewest > 1) {
    double tightest = std::numeric_limits<double>::infinity();
    for (size_t w = 1; w < num_wp; ++w) {
      const double room = window_clearance(sigma[w], params.squeeze_window);
      tightest = std::min(tightest, room - params.slot_clearance);
    }
    // Capped at N before the cast: an open map's clearance may be infinite.
    const double fit_width = std::min(2.0 * tightest / params.column_spacing,
                                      static_cast<double>(num_agents));
    const int fit = tightest > 0.0 ? static_cast<int>(std::floor(fit_width)) + 1 : 1;
    num_files = std::clamp(fit, counts.fewest, counts.most);
  }
  const ColumnPlaces column =
      ColumnOffsets(agent_starts_W, first_yaw, params.column_spacing, num_files);
  // Half the width of the column's files side by side: the least room a squeeze can fit in.
  const double column_half_width = 0.5 * (column.num_files - 1) * params.column_spacing;
  // Several files make a column longer than the squeeze window: a waypoint's room is then the
  // clearance along the whole of it, so that its front ranks do not meet a gap unsqueezed.
  const double window =
      column.num_files == 1
          ? params.squeeze_window
          : std::max(params.squeeze_window, 0.5 * (column.num_ranks - 1) * params.column_spacing);
  const double radius = FormationRadius(formation);
  const double min_scale = MinSlotScale(formation, params);
  double half_width = 0.0;  // largest lateral offset of a slot at unit scale
  for (const Eigen::Vector3d& r : formation.points_ref) half_width = std::max(half_width, std::abs(r.y()));

  result.waypoint_yaws.assign(num_wp, first_yaw);
  result.waypoint_scales.assign(num_wp, 1.0);
  result.waypoint_squeezes.assign(num_wp, 1.0);
  result.agent_paths.assign(num_agents, {});
  for (int i = 0; i < num_agents; ++i) result.agent_paths[i].push_back(agent_starts_W[i]);
  // Scale and squeeze from the clearance nearby, then limited in how fast they grow along the
  // path (kRecoveryPerMetre), so the formation closes up ahead of a gap and opens again after
  // it instead of jumping between waypoints.
  constexpr double kRecoveryPerMetre = 0.5;
  for (size_t w = 1; w < num_wp; ++w) {
    const double room = window_clearance(sigma[w], window) - params.slot_clearance;
    const double scale = radius > 0.0 ? std::clamp(room / radius, min_scale, 1.0) : 1.0;
    result.waypoint_scales[w] = scale;
    if (column.num_files == 1) {
      result.waypoint_squeezes[w] =
          half_width > 0.0 ? std::clamp(room / (scale * half_width), 0.0, 1.0) : 1.0;
    } else {
      // Squeeze 0 is the column's own width, squeeze 1 the formation's.
      const double span = scale * half_width - column_half_width;
      result.waypoint_squeezes[w] =
          span > 0.0 ? std::clamp((room - column_half_width) / span, 0.0, 1.0) : 1.0;
    }
  }
  for (std::vector<double>* v : {&result.waypoint_scales, &result.waypoint_squeezes}) {
    std::vector<double> limited = *v;
    for (size_t w = 1; w < num_wp; ++w) {
      for (size_t u = 1; u < num_wp; ++u) {
        limited[w] = std::min(limited[w], (*v)[u] + kRecoveryPerMetre * std::abs(sigma[w] - sigma[u]));
      }
    }
    *v = limited;
  }
  for (size_t w = 1; w < num_wp; ++w) {
    const double s = sigma[w];
    const double scale = result.waypoint_scales[w];
    const double squeeze = result.waypoint_squeezes[w];
    result.waypoint_yaws[w] = path.Heading(s, result.waypoint_yaws[w - 1]);
    for (int i = 0; i < num_agents; ++i) {
      const Eigen::Vector3d& r = formation.points_ref[i];
      // The agents string out along the path before they close up sideways (the column weight
      // reaches 1 at squeeze 1/2), so that in one file no two slots come closer than in either
      // shape; the blend towards several files keeps no such bound (three files at a 3 m gap:
      // 0.70 m), and the back end's reciprocal term keeps the rest.
      const double column_weight = std::min(1.0, 2.0 * (1.0 - squeeze));
      const double along =
          (1.0 - column_weight) * scale * r.x() + column_weight * column.along[i];
      const double lateral = column.num_files == 1
                                 ? squeeze * scale * r.y()
                                 : column.lateral[i] +
                                       squeeze * (scale * r.y() - column.lateral[i]);
      const double yaw = path.Heading(s + along, result.waypoint_yaws[w]);
      const Eigen::Vector3d normal(-std::sin(yaw), std::cos(yaw), 0.0);
      result.agent_paths[i].push_back(path.At(s + along) + lateral * normal +
                                      Eigen::Vector3d(0.0, 0.0, scale * r.z()));
    }
  }
}

double NarrowestColumnHalfWidth(int num_agents, const FrontEndParams& params) {
  params.Validate();
  CANOPY_REQUIRE(num_agents >= 1, "num_agents must be >= 1, got " << num_agents);
  return 0.5 * (CountFiles(num_agents, params).fewest - 1) * params.column_spacing;
}

std::vector<double> SlotReaches(const Formation& formation, const FrontEndParams& params) {
  formation.Validate();
  params.Validate();
  const int num_agents = formation.num_agents();
  const FileCounts counts = CountFiles(num_agents, params);
  // The column's largest offsets along and across the path, over the file counts it may take
  // (ColumnOffsets: ranks and files centred on the waypoint, column_spacing apart).
  double along = 0.0;
  double lateral = 0.0;
  for (int files = counts.fewest; files <= counts.most; ++files) {
    const int ranks = (num_agents + files - 1) / files;
    along = std::max(along, 0.5 * (ranks - 1) * params.column_spacing);
    lateral = std::max(lateral, 0.5 * (files - 1) * params.column_spacing);
  }
  std::vector<double> reaches;
  reaches.reserve(static_cast<size_t>(num_agents));
  for (const Eigen::Vector3d& r : formation.points_ref) {
    reaches.push_back(
        std::hypot(std::max(std::abs(r.x()), along), std::max(std::abs(r.y()), lateral)));
  }
  return reaches;
}

}  // namespace canopy::planner::formation
