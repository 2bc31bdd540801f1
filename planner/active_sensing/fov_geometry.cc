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

// Convex polygon with at most 3 + 3 vertices (a triangle clipped by three half-planes).
struct SmallPolygon {
  std::array<Eigen::Vector2d, 9> v;
  int n = 0;
};

// Keeps the part of `in` left of the directed edge a -> b (counter-clockwise interior).
void ClipByEdge(const SmallPolygon& in, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                SmallPolygon* out) {
  out->n = 0;
  if (in.n == 0) return;
  const Eigen::Vector2d edge = b - a;
  for (int k = 0; k < in.n; ++k) {
    const Eigen::Vector2d& p = in.v[k];
    const Eigen::Vector2d& q = in.v[(k + 1) % in.n];
    const double sp = Cross(edge, p - a);
    const double sq = Cross(edge, q - a);
    if (sp >= 0.0) out->v[out->n++] = p;
    if ((sp >= 0.0) != (sq >= 0.0)) {
      const double s = sp / (sp - sq);
      out->v[out->n++] = p + s * (q - p);
    }
  }
}

double PolygonArea(const SmallPolygon& polygon) {
  double twice = 0.0;
  for (int k = 0; k < polygon.n; ++k) twice += Cross(polygon.v[k], polygon.v[(k + 1) % polygon.n]);
  return 0.5 * twice;
}

}  // namespace

FovTriangle MakeFovTriangle(const Eigen::Vector2d& p_W, double yaw, double horizontal_fov,
                            double max_depth) {
  CANOPY_REQUIRE(std::isfinite(horizontal_fov) && horizontal_fov > 0.0 &&
                     horizontal_fov < std::numbers::pi,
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

double IntersectionArea(const FovTriangle& a, const FovTriangle& b) {
  // Cheap rejection: the triangles lie in the discs about their centroids through the vertices.
  const Eigen::Vector2d ca = (a.apex_W + a.right_W + a.left_W) / 3.0;
  const Eigen::Vector2d cb = (b.apex_W + b.right_W + b.left_W) / 3.0;
  const double ra = std::sqrt(std::max({(a.apex_W - ca).squaredNorm(),
                                        (a.right_W - ca).squaredNorm(),
                                        (a.left_W - ca).squaredNorm()}));
  const double rb = std::sqrt(std::max({(b.apex_W - cb).squaredNorm(),
                                        (b.right_W - cb).squaredNorm(),
                                        (b.left_W - cb).squaredNorm()}));
  if ((ca - cb).norm() > ra + rb) return 0.0;
  SmallPolygon p0;
  p0.n = 3;
  p0.v[0] = a.apex_W;
  p0.v[1] = a.right_W;
  p0.v[2] = a.left_W;
  // Make both triangles counter-clockwise whatever the caller built.
  if (PolygonArea(p0) < 0.0) std::swap(p0.v[1], p0.v[2]);
  std::array<Eigen::Vector2d, 3> clip = {b.apex_W, b.right_W, b.left_W};
  if (Cross(clip[1] - clip[0], clip[2] - clip[0]) < 0.0) std::swap(clip[1], clip[2]);
  SmallPolygon p1;
  ClipByEdge(p0, clip[0], clip[1], &p1);
  ClipByEdge(p1, clip[1], clip[2], &p0);
  ClipByEdge(p0, clip[2], clip[0], &p1);
  return std::max(0.0, PolygonArea(p1));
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
