#include "planner/active_sensing/fov_geometry.h"

#include <algorithm>
#include <array>
// Boost.Geometry 1.74 trips GCC's -Wmaybe-uninitialized inside its rescale policy (a false
// positive in the library, not in this file).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry/algorithms/append.hpp>
#include <boost/geometry/algorithms/area.hpp>
#include <boost/geometry/algorithms/correct.hpp>
#include <boost/geometry/algorithms/intersection.hpp>
#include <boost/geometry/algorithms/union.hpp>
#include <boost/geometry/geometries/multi_polygon.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop
#include <cmath>
#include <numbers>
#include <vector>

#include "common/check.h"

namespace canopy::planner::active_sensing {
namespace {

namespace bg = boost::geometry;
using BoostPoint = bg::model::d2::point_xy<double>;
// Counter-clockwise, closed rings.
using BoostPolygon = bg::model::polygon<BoostPoint, /*ClockWise=*/false, /*Closed=*/true>;
using BoostMultiPolygon = bg::model::multi_polygon<BoostPolygon>;

BoostPolygon ToBoost(const FovTriangle& t) {
  BoostPolygon polygon;
  bg::append(polygon.outer(), BoostPoint(t.apex_W.x(), t.apex_W.y()));
  bg::append(polygon.outer(), BoostPoint(t.right_W.x(), t.right_W.y()));
  bg::append(polygon.outer(), BoostPoint(t.left_W.x(), t.left_W.y()));
  bg::append(polygon.outer(), BoostPoint(t.apex_W.x(), t.apex_W.y()));
  return polygon;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Keeps the part of the polygon (in, n) left of the directed edge a -> b (counter-clockwise
// interior), written to `out`. Returns the number of vertices kept, or -1 when every vertex is
// inside (nothing is written: the polygon is its own result). Each vertex's side is computed once
// and read by both edges that share it.
int ClipByEdge(const Eigen::Vector2d* in, int n, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
               Eigen::Vector2d* out) {
  const Eigen::Vector2d edge = b - a;
  std::array<double, 9> side;
  int num_inside = 0;
  for (int k = 0; k < n; ++k) {
    side[k] = Cross(edge, in[k] - a);
    num_inside += side[k] >= 0.0 ? 1 : 0;
  }
  if (num_inside == 0) return 0;
  if (num_inside == n) return -1;
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const int next = k + 1 < n ? k + 1 : 0;  // Wraps without a modulo.
    const Eigen::Vector2d& p = in[k];
    const Eigen::Vector2d& q = in[next];
    const double sp = side[k];
    const double sq = side[next];
    if (sp >= 0.0) out[m++] = p;
    if ((sp >= 0.0) != (sq >= 0.0)) {
      const double s = sp / (sp - sq);
      out[m++] = p + s * (q - p);
    }
  }
  return m;
}

double PolygonArea(const Eigen::Vector2d* v, int n) {
  double twice = 0.0;
  for (int k = 0; k < n; ++k) twice += Cross(v[k], v[k + 1 < n ? k + 1 : 0]);
  return 0.5 * twice;
}

// Rate of change of area(a intersect b) when `a` turns about `apex` at 1 rad/s: the integral of
// perp(x - apex) . n_out over the part of each edge of `a` that lies inside `b` (both CCW).
double YawRateOfOverlap(const std::array<Eigen::Vector2d, 3>& a, const Eigen::Vector2d& apex,
                        const std::array<Eigen::Vector2d, 3>& b) {
  double rate = 0.0;
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d& p = a[static_cast<std::size_t>(e)];
    const Eigen::Vector2d& q = a[static_cast<std::size_t>((e + 1) % 3)];
    const Eigen::Vector2d d = q - p;
    const double length = d.norm();
    if (length <= 0.0) continue;
    // Clip the segment p + s d, s in [0, 1], to b's three half-planes (left of each CCW edge).
    double s0 = 0.0;
    double s1 = 1.0;
    for (int f = 0; f < 3 && s0 < s1; ++f) {
      const Eigen::Vector2d& u = b[static_cast<std::size_t>(f)];
      const Eigen::Vector2d edge = b[static_cast<std::size_t>((f + 1) % 3)] - u;
      const double at_p = Cross(edge, p - u);
      const double slope = Cross(edge, d);
      if (slope == 0.0) {
        if (at_p < 0.0) s1 = s0;  // Parallel and outside.
        continue;
      }
      const double s = -at_p / slope;
      if (slope > 0.0) {
        s0 = std::max(s0, s);
      } else {
        s1 = std::min(s1, s);
      }
    }
    if (s1 <= s0) continue;
    // Outward normal of a CCW edge: (d_y, -d_x) / |d|. Normal speed is linear along the edge.
    const Eigen::Vector2d n(d.y() / length, -d.x() / length);
    const Eigen::Vector2d mid = p + 0.5 * (s0 + s1) * d;
    const Eigen::Vector2d r = mid - apex;
    rate += (s1 - s0) * length * (-r.y() * n.x() + r.x() * n.y());
  }
  return rate;
}

std::array<Eigen::Vector2d, 3> CounterClockwise(const FovTriangle& t) {
  std::array<Eigen::Vector2d, 3> v = {t.apex_W, t.right_W, t.left_W};
  if (Cross(v[1] - v[0], v[2] - v[0]) < 0.0) std::swap(v[1], v[2]);
  return v;
}

}  // namespace

FovTriangle MakeFovTriangle(const Eigen::Vector2d& p_W, double yaw, double horizontal_fov,
                            double max_depth) {
  CANOPY_REQUIRE(
      std::isfinite(horizontal_fov) && horizontal_fov > 0.0 && horizontal_fov < std::numbers::pi,
      "horizontal_fov must be in (0, pi) rad, got " << horizontal_fov);
  CANOPY_REQUIRE(std::isfinite(max_depth) && max_depth > 0.0,
                 "max_depth must be > 0 m, got " << max_depth);
  const double half = 0.5 * horizontal_fov;
  FovTriangle t;
  t.apex_W = p_W;
  t.right_W = p_W + max_depth * Eigen::Vector2d(std::cos(yaw - half), std::sin(yaw - half));
  t.left_W = p_W + max_depth * Eigen::Vector2d(std::cos(yaw + half), std::sin(yaw + half));
  return t;
}

double TriangleArea(const FovTriangle& t) {
  return 0.5 * std::abs(Cross(t.right_W - t.apex_W, t.left_W - t.apex_W));
}

FovDisc BoundingDisc(const FovTriangle& t) {
  FovDisc disc;
  disc.center_W = (t.apex_W + t.right_W + t.left_W) / 3.0;
  disc.radius = std::sqrt(std::max({(t.apex_W - disc.center_W).squaredNorm(),
                                    (t.right_W - disc.center_W).squaredNorm(),
                                    (t.left_W - disc.center_W).squaredNorm()}));
  return disc;
}

PreparedTriangle PrepareTriangle(const FovTriangle& t) {
  PreparedTriangle p;
  p.ccw = CounterClockwise(t);
  p.disc = BoundingDisc(t);
  return p;
}

double IntersectionArea(const FovTriangle& a, const FovTriangle& b) {
  return IntersectionArea(PrepareTriangle(a), PrepareTriangle(b));
}

double IntersectionArea(const PreparedTriangle& a, const PreparedTriangle& b) {
  // Cheap rejection: the triangles lie in their discs. Discs that overlap by more than rounding
  // need no square root (a swarm's usually do); the others take the exact test.
  const double reach = a.disc.radius + b.disc.radius;
  const double d2 = (a.disc.center_W - b.disc.center_W).squaredNorm();
  if (!(d2 <= reach * reach * (1.0 - 1e-9)) && std::sqrt(d2) > reach) return 0.0;
  // Clip a by b's three edges, the polygon moving between two buffers only when a clip cuts it.
  // A triangle clipped by three half-planes has at most 3 + 3 vertices, and 9 even when rounding
  // bends it (a clip keeps at most n / 2 + n vertices of n: 3 -> 4 -> 6 -> 9).
  std::array<Eigen::Vector2d, 9> buffers[2];
  const Eigen::Vector2d* polygon = a.ccw.data();
  int n = 3;
  int next_buffer = 0;
  for (int e = 0; e < 3; ++e) {
    Eigen::Vector2d* out = buffers[next_buffer].data();
    const int m = ClipByEdge(polygon, n, b.ccw[static_cast<std::size_t>(e)],
                             b.ccw[static_cast<std::size_t>(e < 2 ? e + 1 : 0)], out);
    if (m == 0) return 0.0;
    if (m > 0) {
      polygon = out;
      n = m;
      next_buffer ^= 1;
    }
  }
  return std::max(0.0, PolygonArea(polygon, n));
}

double IntersectionAreaAndYawGradient(const FovTriangle& a, const FovTriangle& b, double* d_yaw_a,
                                      double* d_yaw_b) {
  const PreparedTriangle pa = PrepareTriangle(a);
  const PreparedTriangle pb = PrepareTriangle(b);
  const double area = IntersectionArea(pa, pb);
  const bool touching = area > 0.0;
  if (d_yaw_a != nullptr) *d_yaw_a = touching ? YawRateOfOverlap(pa.ccw, a.apex_W, pb.ccw) : 0.0;
  if (d_yaw_b != nullptr) *d_yaw_b = touching ? YawRateOfOverlap(pb.ccw, b.apex_W, pa.ccw) : 0.0;
  return area;
}

double IntersectionAreaBoost(const FovTriangle& a, const FovTriangle& b) {
  BoostPolygon pa = ToBoost(a);
  BoostPolygon pb = ToBoost(b);
  bg::correct(pa);
  bg::correct(pb);
  BoostMultiPolygon out;
  bg::intersection(pa, pb, out);
  return bg::area(out);
}

double UnionArea(std::span<const FovTriangle> triangles) {
  BoostMultiPolygon accumulated;
  for (const FovTriangle& t : triangles) {
    BoostPolygon p = ToBoost(t);
    bg::correct(p);
    BoostMultiPolygon merged;
    bg::union_(accumulated, p, merged);
    accumulated = std::move(merged);
  }
  return bg::area(accumulated);
}

double FovOverlapRate(std::span<const FovTriangle> triangles) {
  double sum = 0.0;
  for (const FovTriangle& t : triangles) sum += TriangleArea(t);
  if (triangles.empty() || sum <= 0.0) return 0.0;
  return 1.0 - UnionArea(triangles) / sum;
}

}  // namespace canopy::planner::active_sensing
