#pragma once

#include <Eigen/Core>
#include <array>
#include <span>

namespace canopy::planner::active_sensing {

/// A camera's field of view projected onto one horizontal plane (Sec. IV, Fig. 3, Peng et al.):
/// an isosceles triangle with its apex at the camera's xy position, half-angle FOV/2 about the
/// yaw, and its two equal sides of length max depth. Frame W (xy), m. Vertices counter-clockwise.
struct FovTriangle {
  Eigen::Vector2d apex_W = Eigen::Vector2d::Zero();   ///< The camera's xy position, m.
  Eigen::Vector2d right_W = Eigen::Vector2d::Zero();  ///< apex + depth (cos, sin)(yaw - fov/2), m.
  Eigen::Vector2d left_W = Eigen::Vector2d::Zero();   ///< apex + depth (cos, sin)(yaw + fov/2), m.
};

/// Builds the projected FOV triangle of a camera at `p_W` (xy, m) looking along `yaw` (rad, about
/// W z) with horizontal field of view `horizontal_fov` (rad, in (0, pi)) and side length
/// `max_depth` (m, > 0). Throws std::invalid_argument on a bad fov or depth.
FovTriangle MakeFovTriangle(const Eigen::Vector2d& p_W, double yaw, double horizontal_fov,
                            double max_depth);

/// Area of a triangle, m^2 (0.5 depth^2 sin(fov) for a FovTriangle).
double TriangleArea(const FovTriangle& triangle);

/// Area of the intersection of two FOV triangles, m^2, by clipping one convex triangle against
/// the other's three half-planes (Sutherland-Hodgman). The same quantity as
/// IntersectionAreaBoost at a fraction of its cost (BM_Dpso against BM_Dpso_Boost,
/// docs/benchmarks.md); tests check that both agree.
double IntersectionArea(const FovTriangle& a, const FovTriangle& b);

/// A disc that holds a FovTriangle: its centroid, and the distance from there to the farthest
/// vertex, m. Two triangles whose discs are apart do not intersect.
struct FovDisc {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();
  double radius = 0.0;
};
FovDisc BoundingDisc(const FovTriangle& triangle);

/// A FovTriangle prepared for many IntersectionArea calls: its vertices counter-clockwise (apex
/// first) and its BoundingDisc. A sum over pairs prepares N triangles instead of N (N - 1).
struct PreparedTriangle {
  std::array<Eigen::Vector2d, 3> ccw;
  FovDisc disc;
};
PreparedTriangle PrepareTriangle(const FovTriangle& triangle);

/// IntersectionArea of two prepared triangles: the same value, bit for bit.
double IntersectionArea(const PreparedTriangle& a, const PreparedTriangle& b);

/// IntersectionArea with its analytic derivatives with respect to rotating `a` (`d_yaw_a`) and
/// `b` (`d_yaw_b`) about their apexes, m^2/rad (either may be null). By Reynolds' transport: the
/// rate is the integral, over the part of a's boundary inside b, of the boundary's normal speed
/// (perp(x - apex) . n) - exact on each straight piece from its midpoint. Defined where no edges
/// of a and b overlap collinearly.
double IntersectionAreaAndYawGradient(const FovTriangle& a, const FovTriangle& b, double* d_yaw_a,
                                      double* d_yaw_b);

/// Area of the intersection of two FOV triangles, m^2, by boost::geometry::intersection of the
/// two polygons, as the paper computes it. The reference for IntersectionArea.
double IntersectionAreaBoost(const FovTriangle& a, const FovTriangle& b);

/// Area of the union of the triangles, m^2, by successive boost::geometry::union_.
double UnionArea(std::span<const FovTriangle> triangles);

/// FOV overlap rate = 1 - area(union) / sum of areas (PAPER.md section 2), in [0, 1): 0 when the
/// triangles are disjoint, 1 - 1/N for N identical ones. 0 for an empty set.
double FovOverlapRate(std::span<const FovTriangle> triangles);

}  // namespace canopy::planner::active_sensing
