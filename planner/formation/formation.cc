#include "planner/formation/formation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/check.h"

namespace canopy::planner::formation {

void Formation::Validate() const {
  if (points_ref.size() < 2) {
    throw std::invalid_argument("Formation::Validate: points_ref needs >= 2 points, has " +
                                std::to_string(points_ref.size()));
  }
  for (const Eigen::Vector3d& p : points_ref) {
    if (!p.allFinite()) throw std::invalid_argument("Formation::Validate: non-finite point");
  }
  const int n = num_agents();
  if (agent0 < 0 || agent0 >= n || agent1 < 0 || agent1 >= n || agent0 == agent1) {
    throw std::invalid_argument("Formation::Validate: bad agent0/agent1 = " +
                                std::to_string(agent0) + "/" + std::to_string(agent1));
  }
  if ((points_ref[agent0].head<2>() - points_ref[agent1].head<2>()).norm() < 1e-6) {
    throw std::invalid_argument("Formation::Validate: agents 0 and 1 share their xy position");
  }
}

Formation FromPoints(const std::string& name, const std::vector<Eigen::Vector3d>& points,
                     int agent0, int agent1) {
  const int n = static_cast<int>(points.size());
  CANOPY_REQUIRE(n >= 2, "points needs >= 2 entries, has " << n);
  if (agent0 < 0 && agent1 < 0) {
    double best = -1.0;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const double d = (points[i].head<2>() - points[j].head<2>()).norm();
        if (d > best + 1e-9) {
          best = d;
          agent0 = i;
          agent1 = j;
        }
      }
    }
  }
  CANOPY_REQUIRE(agent0 >= 0 && agent0 < n && agent1 >= 0 && agent1 < n && agent0 != agent1,
                 "bad agent0/agent1 = " << agent0 << "/" << agent1);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centroid += p;
  centroid /= n;
  Formation f;
  f.name = name;
  f.points_ref.push_back(points[agent0] - centroid);
  f.points_ref.push_back(points[agent1] - centroid);
  for (int i = 0; i < n; ++i) {
    if (i != agent0 && i != agent1) f.points_ref.push_back(points[i] - centroid);
  }
  f.agent0 = 0;
  f.agent1 = 1;
  f.Validate();
  return f;
}

Formation Diamond() {
  return FromPoints("diamond",
                    {{0.9, 0.0, 0.0}, {-0.9, 0.0, 0.0}, {0.0, 0.9, 0.0}, {0.0, -0.9, 0.0}});
}

namespace {

// A slot coordinate rounded to the nanometre, so that decimal spacings give the decimal
// positions (1.5 * 1.2 is 1.7999999999999998 in binary, the slot is 1.8 m).
double Slot(double v) { return std::round(v * 1e9) / 1e9; }

void RequireSpacing(double spacing) {
  CANOPY_REQUIRE(std::isfinite(spacing) && spacing > 0.0, "spacing must be > 0 m, got " << spacing);
}

}  // namespace

Formation Line(int n, double spacing) {
  CANOPY_REQUIRE(n >= 2, "a line needs >= 2 agents, got " << n);
  RequireSpacing(spacing);
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < n; ++k) p.emplace_back(0.0, Slot((0.5 * (n - 1) - k) * spacing), 0.0);
  return FromPoints("line", p);
}

Formation Grid(int rows, int columns, double spacing) {
  CANOPY_REQUIRE(rows >= 1 && columns >= 1 && rows * columns >= 2,
                 "a grid needs >= 2 agents, got " << rows << " x " << columns);
  RequireSpacing(spacing);
  std::vector<Eigen::Vector3d> p;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      p.emplace_back(Slot((0.5 * (rows - 1) - r) * spacing),
                     Slot((0.5 * (columns - 1) - c) * spacing), 0.0);
    }
  }
  return FromPoints("grid", p);
}

Formation Wedge(int n, double spacing) {
  CANOPY_REQUIRE(n >= 2, "a wedge needs >= 2 agents, got " << n);
  RequireSpacing(spacing);
  const double arm = std::sqrt(0.5) * spacing;  // per slot, back and aside
  std::vector<Eigen::Vector3d> p = {Eigen::Vector3d::Zero()};
  for (int k = 1; k < n; ++k) {
    const int along = (k + 1) / 2;
    const double side = k % 2 == 1 ? 1.0 : -1.0;
    p.emplace_back(Slot(-along * arm), Slot(side * along * arm), 0.0);
  }
  return FromPoints("wedge", p);
}

Formation Circle(int n, double spacing) {
  CANOPY_REQUIRE(n >= 3, "a circle needs >= 3 agents, got " << n);
  RequireSpacing(spacing);
  const double radius = spacing / (2.0 * std::sin(std::numbers::pi / n));
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    p.emplace_back(Slot(radius * std::cos(a)), Slot(radius * std::sin(a)), 0.0);
  }
  return FromPoints("circle", p);
}

Formation Rectangle() {
  Formation f = Grid(2, 3);
  f.name = "rectangle";
  return f;
}

Formation Triangle() {
  return FromPoints("triangle", {{1.05, 0.0, 0.0},
                                 {0.0, 0.6, 0.0},
                                 {0.0, -0.6, 0.0},
                                 {-1.05, 1.2, 0.0},
                                 {-1.05, 0.0, 0.0},
                                 {-1.05, -1.2, 0.0}});
}

Formation FormationByName(const std::string& name) {
  if (name == "diamond") return Diamond();
  if (name == "line") return Line();
  if (name == "rectangle") return Rectangle();
  if (name == "triangle") return Triangle();
  throw std::invalid_argument("FormationByName: unknown formation '" + name + "'");
}

DesiredPositionMap DesiredPositionCoefficients(const Formation& formation, int agent) {
  CANOPY_REQUIRE(agent >= 0 && agent < formation.num_agents(), "agent = " << agent);
  const Eigen::Vector3d& r0 = formation.points_ref[formation.agent0];
  const Eigen::Vector3d& r1 = formation.points_ref[formation.agent1];
  const Eigen::Vector3d& ri = formation.points_ref[agent];
  // Complex w = (r_i - r0) / (r1 - r0); q_hat = q0 + w (q1 - q0) in the xy plane.
  const double dx = r1.x() - r0.x();
  const double dy = r1.y() - r0.y();
  const double ex = ri.x() - r0.x();
  const double ey = ri.y() - r0.y();
  const double den = dx * dx + dy * dy;
  CANOPY_REQUIRE(den > 0.0, "agents 0 and 1 share their xy position");
  const double wr = (ex * dx + ey * dy) / den;
  const double wi = (ey * dx - ex * dy) / den;
  Eigen::Matrix2d w;
  w << wr, -wi, wi, wr;
  DesiredPositionMap map;
  map.coefficients.block<2, 2>(0, 0) = Eigen::Matrix2d::Identity() - w;
  map.coefficients.block<2, 2>(0, 3) = w;
  map.coefficients(2, 2) = 0.5;
  map.coefficients(2, 5) = 0.5;
  map.offset.z() = ri.z() - 0.5 * (r0.z() + r1.z());
  return map;
}

Eigen::Vector3d DesiredPosition(const Formation& formation, int agent, const Eigen::Vector3d& q0_W,
                                const Eigen::Vector3d& q1_W) {
  const DesiredPositionMap map = DesiredPositionCoefficients(formation, agent);
  Eigen::Matrix<double, 6, 1> q;
  q << q0_W, q1_W;
  return map.coefficients * q + map.offset;
}

double FormationRadius(const Formation& formation) {
  double r = 0.0;
  for (const Eigen::Vector3d& p : formation.points_ref) r = std::max(r, p.head<2>().norm());
  return r;
}

double ReferenceBaseline(const Formation& formation) {
  return (formation.points_ref[formation.agent0] - formation.points_ref[formation.agent1]).norm();
}

std::vector<Eigen::Vector3d> PlaceFormation(const Formation& formation,
                                            const Eigen::Vector3d& center_W, double yaw,
                                            double scale) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  std::vector<Eigen::Vector3d> out;
  out.reserve(formation.points_ref.size());
  for (const Eigen::Vector3d& r : formation.points_ref) {
    out.emplace_back(center_W.x() + scale * (c * r.x() - s * r.y()),
                     center_W.y() + scale * (s * r.x() + c * r.y()), center_W.z() + scale * r.z());
  }
  return out;
}

}  // namespace canopy::planner::formation
