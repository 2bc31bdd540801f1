#include "world_gen/generators.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/random.h"
#include "common/rng_streams.h"

namespace canopy::world_gen {
namespace {

void Require(bool ok, const char* who, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string(who) + ": " + field + " " + what);
}

bool Finite(double x) { return std::isfinite(x); }

// Uniform grid over the plane for neighbour queries during dart throwing.
class DiskGrid {
 public:
  DiskGrid(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double cell)
      : lo_(lo), cell_(std::max(cell, 0.05)) {
    nx_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_)));
    ny_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_)));
    cells_.resize(static_cast<size_t>(nx_) * ny_);
  }
  void Insert(int index, const Eigen::Vector2d& p) { cells_[CellOf(p)].push_back(index); }
  template <typename Fn>
  bool AnyNear(const Eigen::Vector2d& p, double reach, Fn&& conflicts) const {
    const int r = static_cast<int>(std::ceil(reach / cell_));
    const int cx = Clamp(static_cast<int>((p.x() - lo_.x()) / cell_), nx_);
    const int cy = Clamp(static_cast<int>((p.y() - lo_.y()) / cell_), ny_);
    for (int ix = std::max(0, cx - r); ix <= std::min(nx_ - 1, cx + r); ++ix) {
      for (int iy = std::max(0, cy - r); iy <= std::min(ny_ - 1, cy + r); ++iy) {
        for (int idx : cells_[static_cast<size_t>(ix) * ny_ + iy]) {
          if (conflicts(idx)) return true;
        }
      }
    }
    return false;
  }

 private:
  static int Clamp(int i, int n) { return std::min(std::max(i, 0), n - 1); }
  size_t CellOf(const Eigen::Vector2d& p) const {
    const int cx = Clamp(static_cast<int>((p.x() - lo_.x()) / cell_), nx_);
    const int cy = Clamp(static_cast<int>((p.y() - lo_.y()) / cell_), ny_);
    return static_cast<size_t>(cx) * ny_ + cy;
  }
  Eigen::Vector2d lo_;
  double cell_;
  int nx_ = 1;
  int ny_ = 1;
  std::vector<std::vector<int>> cells_;
};

// A wall from a to b. With `close_corners`, it extends half a thickness past both ends so that
// two walls meeting at a right angle leave no gap.
Box MakeWall(int id, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double thickness,
             double height, double ground_z, bool close_corners = true) {
  Box box;
  box.id = id;
  box.kind = "wall";
  const Eigen::Vector2d mid = 0.5 * (a + b);
  const Eigen::Vector2d d = b - a;
  box.center_W = Eigen::Vector3d(mid.x(), mid.y(), ground_z + 0.5 * height);
  const double extra = close_corners ? 0.5 * thickness : 0.0;
  box.half_extents = Eigen::Vector3d(0.5 * d.norm() + extra, 0.5 * thickness, 0.5 * height);
  box.yaw = std::atan2(d.y(), d.x());
  return box;
}

}  // namespace

void ForestParams::Validate() const {
  const char* who = "ForestParams";
  Require(area_min.allFinite() && area_max.allFinite() && (area_max - area_min).minCoeff() > 0.0,
          who, "area_min/area_max", "must be finite with area_min < area_max");
  Require(num_trees >= 0, who, "num_trees", "must be >= 0");
  Require(Finite(density) && density >= 0.0, who, "density", "must be >= 0");
  Require(Finite(min_diameter) && min_diameter > 0.0, who, "min_diameter", "must be > 0");
  Require(Finite(max_diameter) && max_diameter >= min_diameter, who, "max_diameter",
          "must be >= min_diameter");
  Require(Finite(min_spacing) && min_spacing >= 0.0, who, "min_spacing", "must be >= 0");
  Require(Finite(min_gap) && min_gap >= 0.0, who, "min_gap", "must be >= 0");
  Require(Finite(min_height) && min_height > 0.0, who, "min_height", "must be > 0");
  Require(Finite(max_height) && max_height >= min_height, who, "max_height",
          "must be >= min_height");
  Require(start_W.allFinite() && goal_W.allFinite(), who, "start/goal", "must be finite");
  Require(Finite(keep_out_radius) && keep_out_radius >= 0.0, who, "keep_out_radius",
          "must be >= 0");
  Require(Finite(margin) && margin >= 0.0, who, "margin", "must be >= 0");
  Require(max_attempts > 0, who, "max_attempts", "must be > 0");
}

void SharpCornerParams::Validate() const {
  const char* who = "SharpCornerParams";
  Require(Finite(corridor_width) && corridor_width > 0.0, who, "corridor_width", "must be > 0");
  Require(Finite(leg1_length) && leg1_length > corridor_width, who, "leg1_length",
          "must exceed corridor_width");
  Require(Finite(leg2_length) && leg2_length > corridor_width, who, "leg2_length",
          "must exceed corridor_width");
  Require(Finite(wall_height) && wall_height > 0.0, who, "wall_height", "must be > 0");
  Require(Finite(wall_thickness) && wall_thickness > 0.0, who, "wall_thickness", "must be > 0");
  Require(num_obstacles >= 0, who, "num_obstacles", "must be >= 0");
  Require(Finite(obstacle_diameter) && obstacle_diameter > 0.0 &&
              obstacle_diameter < corridor_width,
          who, "obstacle_diameter", "must be in (0, corridor_width)");
  Require(Finite(obstacle_zone) && obstacle_zone > 0.0, who, "obstacle_zone", "must be > 0");
  Require(Finite(flight_height), who, "flight_height", "must be finite");
  Require(max_attempts > 0, who, "max_attempts", "must be > 0");
}

void NarrowCorridorParams::Validate() const {
  const char* who = "NarrowCorridorParams";
  Require(Finite(corridor_width) && corridor_width > 0.0, who, "corridor_width", "must be > 0");
  Require(Finite(corridor_length) && corridor_length > 0.0, who, "corridor_length",
          "must be > 0");
  Require(Finite(funnel_width) && funnel_width >= corridor_width, who, "funnel_width",
          "must be >= corridor_width");
  Require(Finite(funnel_length) && funnel_length > 0.0, who, "funnel_length", "must be > 0");
  Require(Finite(wall_height) && wall_height > 0.0, who, "wall_height", "must be > 0");
  Require(Finite(wall_thickness) && wall_thickness > 0.0, who, "wall_thickness", "must be > 0");
  Require(num_trees >= 0, who, "num_trees", "must be >= 0");
  Require(Finite(approach_length) && approach_length > 0.0, who, "approach_length",
          "must be > 0");
  Require(Finite(flight_height), who, "flight_height", "must be finite");
}

void EmptyParams::Validate() const {
  Require(bounds_min.allFinite() && bounds_max.allFinite() &&
              (bounds_max - bounds_min).minCoeff() > 0.0,
          "EmptyParams", "bounds_min/bounds_max", "must be finite with bounds_min < bounds_max");
  Require(start_W.allFinite() && goal_W.allFinite(), "EmptyParams", "start/goal",
          "must be finite");
}

GeneratedWorld GenerateForest(const ForestParams& params, std::uint64_t seed) {
  params.Validate();
  Rng rng = Rng::ForStream(seed, rng_streams::kForest);
  const Eigen::Vector2d extent = params.area_max - params.area_min;
  const int target = params.density > 0.0
                         ? static_cast<int>(std::lround(params.density * extent.prod()))
                         : params.num_trees;
  GeneratedWorld out;
  out.start_W = params.start_W;
  out.goal_W = params.goal_W;
  WorldDescription& w = out.world;
  w.name = "forest";
  Eigen::Vector2d lo = params.area_min.cwiseMin(params.start_W.head<2>()).cwiseMin(params.goal_W.head<2>());
  Eigen::Vector2d hi = params.area_max.cwiseMax(params.start_W.head<2>()).cwiseMax(params.goal_W.head<2>());
  // The operating area: the forest's full width in y (so that a formation has to fly through
  // it, not around it), and in x the forest, start and goal plus the margin.
  w.bounds_min = Eigen::Vector2d(lo.x() - params.margin, params.area_min.y());
  w.bounds_max = Eigen::Vector2d(hi.x() + params.margin, params.area_max.y());
  const double reach = std::max(params.min_spacing, params.max_diameter + params.min_gap);
  DiskGrid grid(params.area_min, params.area_max, reach);
  int attempts = 0;
  while (static_cast<int>(w.cylinders.size()) < target) {
    if (++attempts > params.max_attempts) {
      std::ostringstream msg;
      msg << "GenerateForest: placed only " << w.cylinders.size() << " of " << target
          << " trees in " << params.max_attempts
          << " attempts; lower num_trees/density or min_spacing";
      throw std::runtime_error(msg.str());
    }
    const Eigen::Vector2d p(rng.Uniform(params.area_min.x(), params.area_max.x()),
                            rng.Uniform(params.area_min.y(), params.area_max.y()));
    const double radius = 0.5 * rng.Uniform(params.min_diameter, params.max_diameter);
    const double height = params.min_height == params.max_height
                              ? params.min_height
                              : rng.Uniform(params.min_height, params.max_height);
    if ((p - params.start_W.head<2>()).norm() < params.keep_out_radius + radius) continue;
    if ((p - params.goal_W.head<2>()).norm() < params.keep_out_radius + radius) continue;
    const bool conflict = grid.AnyNear(p, reach, [&](int idx) {
      const Cylinder& o = w.cylinders[static_cast<size_t>(idx)];
      const double dist = (o.center_W - p).norm();
      return dist < params.min_spacing || dist < o.radius + radius + params.min_gap;
    });
    if (conflict) continue;
    Cylinder c;
    c.id = static_cast<int>(w.cylinders.size());
    c.kind = "tree";
    c.center_W = p;
    c.radius = radius;
    c.height = height;
    grid.Insert(c.id, p);
    w.cylinders.push_back(c);
  }
  Validate(w);
  return out;
}

GeneratedWorld GenerateSharpCorner(const SharpCornerParams& p, std::uint64_t seed) {
  p.Validate();
  Rng rng = Rng::ForStream(seed, rng_streams::kSharpCorner);
  GeneratedWorld out;
  WorldDescription& w = out.world;
  w.name = "sharp_corner";
  const double half = 0.5 * p.corridor_width;
  const double L1 = p.leg1_length;  // x of the corridor's far (outer) wall of leg 1.
  const double L2 = p.leg2_length;
  // Leg 1: y in [-half, half], x from -2 to L1. Leg 2: x in [L1 - 2 half, L1], y up to L2.
  const double x_inner = L1 - p.corridor_width;  // inner corner x
  int id = 0;
  const double t = p.wall_thickness;
  const double h = p.wall_height;
  const double gz = w.ground_z;
  // Outer walls: bottom wall along leg 1, far wall of leg 2 (x = L1), back wall at start.
  w.boxes.push_back(MakeWall(id++, {-2.0, -half - 0.5 * t}, {L1 + 0.5 * t, -half - 0.5 * t}, t, h, gz));
  w.boxes.push_back(MakeWall(id++, {L1 + 0.5 * t, -half - 0.5 * t}, {L1 + 0.5 * t, L2}, t, h, gz));
  w.boxes.push_back(MakeWall(id++, {-2.0, -half - 0.5 * t}, {-2.0, half + 0.5 * t}, t, h, gz));
  // Inner walls: top wall of leg 1 up to the inner corner, then the inner wall of leg 2.
  w.boxes.push_back(MakeWall(id++, {-2.0, half + 0.5 * t}, {x_inner - 0.5 * t, half + 0.5 * t}, t, h, gz));
  w.boxes.push_back(MakeWall(id++, {x_inner - 0.5 * t, half + 0.5 * t}, {x_inner - 0.5 * t, L2}, t, h, gz));
  out.start_W = Eigen::Vector3d(0.5, 0.0, p.flight_height);
  out.goal_W = Eigen::Vector3d(L1 - half, L2 - 2.0, p.flight_height);
  // Poles in leg 2, just past the corner, hidden from the start by the inner wall.
  const double r = 0.5 * p.obstacle_diameter;
  int placed = 0;
  int attempts = 0;
  while (placed < p.num_obstacles && attempts++ < p.max_attempts) {
    const Eigen::Vector2d c(rng.Uniform(x_inner + r + 0.3, L1 - r - 0.3),
                            rng.Uniform(half + 0.5, half + p.obstacle_zone));
    bool ok = true;
    for (const Cylinder& o : w.cylinders) {
      if ((o.center_W - c).norm() < 2.0 * r + 1.0) ok = false;
    }
    if (!ok) continue;
    // Every sight line from the start to the pole's outline must be blocked by a wall.
    for (double side : {-1.0, 0.0, 1.0}) {
      const Eigen::Vector3d target(c.x(), c.y() + side * r, out.start_W.z());
      const Eigen::Vector3d dir = target - out.start_W;
      int hit = kNoId;
      IntersectRay(w, out.start_W, dir, dir.norm(), &hit);
      if (hit == kNoId) ok = false;
    }
    if (!ok) continue;
    Cylinder cyl;
    cyl.id = id++;
    cyl.kind = "pole";
    cyl.center_W = c;
    cyl.radius = r;
    cyl.height = h;
    w.cylinders.push_back(cyl);
    ++placed;
  }
  if (placed < p.num_obstacles) {
    throw std::runtime_error("GenerateSharpCorner: placed only " + std::to_string(placed) + " of " +
                             std::to_string(p.num_obstacles) +
                             " poles; lower num_obstacles or widen obstacle_zone");
  }
  w.bounds_min = Eigen::Vector2d(-4.0, -half - 4.0);
  w.bounds_max = Eigen::Vector2d(L1 + 4.0, L2 + 4.0);
  Validate(w);
  return out;
}

GeneratedWorld GenerateNarrowCorridor(const NarrowCorridorParams& p, std::uint64_t seed) {
  p.Validate();
  Rng rng = Rng::ForStream(seed, rng_streams::kNarrowCorridor);
  GeneratedWorld out;
  WorldDescription& w = out.world;
  w.name = "narrow_corridor";
  const double t = p.wall_thickness;
  const double h = p.wall_height;
  const double hw = 0.5 * p.corridor_width + 0.5 * t;
  const double hf = 0.5 * p.funnel_width + 0.5 * t;
  const double x0 = 0.0;                      // funnel mouth
  const double x1 = x0 + p.funnel_length;     // corridor entry
  const double x2 = x1 + p.corridor_length;   // corridor exit
  const double x3 = x2 + p.funnel_length;     // exit funnel mouth
  int id = 0;
  for (double s : {-1.0, 1.0}) {
    w.boxes.push_back(MakeWall(id++, {x0, s * hf}, {x1, s * hw}, t, h, w.ground_z, false));
    w.boxes.push_back(MakeWall(id++, {x1, s * hw}, {x2, s * hw}, t, h, w.ground_z, false));
    w.boxes.push_back(MakeWall(id++, {x2, s * hw}, {x3, s * hf}, t, h, w.ground_z, false));
  }
  out.start_W = Eigen::Vector3d(x0 - p.approach_length, 0.0, p.flight_height);
  out.goal_W = Eigen::Vector3d(x3 + p.approach_length, 0.0, p.flight_height);
  const double y_extent = std::max(hf + 2.0, 8.0);
  w.bounds_min = Eigen::Vector2d(out.start_W.x() - 4.0, -y_extent - 2.0);
  w.bounds_max = Eigen::Vector2d(out.goal_W.x() + 4.0, y_extent + 2.0);
  // Sparse trees beside the approach and exit, away from the centre line.
  int placed = 0;
  int attempts = 0;
  while (placed < p.num_trees && attempts++ < 100000) {
    const bool before = rng.Bernoulli(0.5);
    const double x = before ? rng.Uniform(out.start_W.x() + 3.0, x0 - 1.0)
                            : rng.Uniform(x3 + 1.0, out.goal_W.x() - 3.0);
    const double y = rng.Uniform(-y_extent, y_extent);
    const double r = 0.5 * rng.Uniform(0.25, 0.6);
    if (std::abs(y) < 2.5 + r) continue;  // keep the centre line open
    const Eigen::Vector2d c(x, y);
    bool ok = true;
    for (const Cylinder& o : w.cylinders) {
      if ((o.center_W - c).norm() < 1.5) ok = false;
    }
    if (!ok) continue;
    Cylinder cyl;
    cyl.id = id++;
    cyl.center_W = c;
    cyl.radius = r;
    cyl.height = h;
    w.cylinders.push_back(cyl);
    ++placed;
  }
  Validate(w);
  return out;
}

GeneratedWorld GenerateEmpty(const EmptyParams& params) {
  params.Validate();
  GeneratedWorld out;
  out.world.name = "empty";
  out.world.bounds_min = params.bounds_min;
  out.world.bounds_max = params.bounds_max;
  out.start_W = params.start_W;
  out.goal_W = params.goal_W;
  return out;
}

}  // namespace canopy::world_gen
