#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace canopy::planner::formation {

/// A reference formation P_ref (PAPER.md section 3, Eq. (5), Peng et al.). Points are in the
/// formation frame F: +x is the direction of travel, +y to the left, z up, centred on their
/// centroid, m. Agents `agent0` and `agent1` define the similarity transform of every other
/// agent's desired position; the factories reorder the points so that these are agents 0 and 1
/// and that they are the two agents farthest apart.
///
/// Spacing: the UAVs are 0.98 kg quadrotors with 0.26 m arms (about 0.7 m across the props), so
/// the built-in formations keep neighbours 1.2-1.3 m apart (at least 0.5 m between prop discs)
/// while staying small enough to pass the default forest's gaps once shrunk.
struct Formation {
  std::string name;                         ///< "diamond", "line", ... informative only.
  std::vector<Eigen::Vector3d> points_ref;  ///< Reference slots, frame F, m; >= 2, centroid 0.
  int agent0 = 0;                           ///< Index of the first transform-defining agent.
  int agent1 = 1;                           ///< Index of the second, != agent0, distinct xy.

  int num_agents() const { return static_cast<int>(points_ref.size()); }
  /// Throws std::invalid_argument when there are < 2 points, non-finite values, bad agent
  /// indices or when agents 0 and 1 share their xy position (the transform is undefined).
  void Validate() const;
};

/// 4 agents on a diamond: front/back 0.9 m ahead/behind, left/right 0.9 m aside (neighbours
/// 1.27 m apart). Agents 0 and 1 are front and back.
Formation Diamond();
/// Neighbour distance of the built-in shapes that take a count, m.
inline constexpr double kDefaultSpacing = 1.2;

/// n >= 2 agents abreast along y, `spacing` (> 0, m) apart. Agents 0 and 1 are the two ends.
Formation Line(int n = 4, double spacing = kDefaultSpacing);
/// rows x columns agents (rows, columns >= 1, at least 2 agents): rows across the direction of
/// travel, the first in front, `spacing` apart along x and y. Agents 0 and 1 are opposite corners.
Formation Grid(int rows, int columns, double spacing = kDefaultSpacing);
/// n >= 2 agents in a V whose apex leads: the apex, then alternately the left and the right arm,
/// each 45 deg behind the abreast line, `spacing` apart along each arm (the two first arm slots
/// are 1.41 spacing apart).
Formation Wedge(int n, double spacing = kDefaultSpacing);
/// n >= 3 agents on a circle, neighbours `spacing` apart, the first in front.
Formation Circle(int n, double spacing = kDefaultSpacing);
/// 6 agents, 2 rows (x = +-0.6 m) of 3 (y = -1.2, 0, 1.2 m): Grid(2, 3). Agents 0 and 1 are
/// opposite corners.
Formation Rectangle();
/// 6 agents in rows of 1-2-3 (apex forward), rows 1.05 m apart, 1.2 m between row neighbours
/// (1.21 m between rows).
/// Agents 0 and 1 are the two farthest apart.
Formation Triangle();
/// Formation from any list of points (scenario files). The points are centred on their
/// centroid. When agent0/agent1 are -1, the farthest pair is chosen (lowest indices on ties).
/// The points are reordered so that the chosen pair becomes agents 0 and 1, the others keep
/// their relative order. Throws std::invalid_argument on bad input.
Formation FromPoints(const std::string& name, const std::vector<Eigen::Vector3d>& points,
                     int agent0 = -1, int agent1 = -1);
/// Built-in formation by name ("diamond", "line", "rectangle", "triangle"); throws otherwise.
Formation FormationByName(const std::string& name);

/// The desired position as an affine function of the two defining agents:
/// q_hat_i = coefficients * [q_agent0; q_agent1] + offset (PAPER.md section 3: in xy the complex
/// similarity a = (q1 - q0)/(r1 - r0), b = q0 - a r0, q_hat = a r_i + b, which is linear; in z
/// the mean height of agents 0 and 1 plus r_i,z minus their mean reference height, whose
/// constant part is `offset`).
struct DesiredPositionMap {
  Eigen::Matrix<double, 3, 6> coefficients =
      Eigen::Matrix<double, 3, 6>::Zero();           ///< d q_hat / d [q0; q1].
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< Constant part (z only), m.
};

/// The affine map of `agent`'s desired position; throws std::invalid_argument on a bad index.
DesiredPositionMap DesiredPositionCoefficients(const Formation& formation, int agent);

/// The desired position q_hat of `agent` given the positions of agents `formation.agent0`
/// (q0_W) and `formation.agent1` (q1_W), frame W, m. Exact for agents 0 and 1 themselves.
Eigen::Vector3d DesiredPosition(const Formation& formation, int agent, const Eigen::Vector3d& q0_W,
                                const Eigen::Vector3d& q1_W);

/// Largest xy distance of a reference slot from the centroid, m (the formation's radius).
double FormationRadius(const Formation& formation);

/// Distance between agents 0 and 1 in the reference formation, d_ref of Eq. (8), m.
double ReferenceBaseline(const Formation& formation);

/// Slot positions of a formation placed with centre c_W, heading yaw (rotation about W z of the
/// frame F) and scale factor `scale`: p_i = c_W + scale * R_z(yaw) * r_i, frame W, m.
std::vector<Eigen::Vector3d> PlaceFormation(const Formation& formation,
                                            const Eigen::Vector3d& center_W, double yaw,
                                            double scale);

}  // namespace canopy::planner::formation
