#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "planner/formation/formation.h"
#include "planner/map_interfaces.h"

namespace canopy::planner::formation {

/// All agents' control points: element i is agent i's 3 x n matrix (W, m), n >= 4, the same n
/// for every agent; columns 0..2 are fixed by the start state (PAPER.md section 3).
using ControlPoints = std::vector<Eigen::Matrix3Xd>;

/// First control point index that is a decision variable (q_0..q_2 are fixed).
inline constexpr int kFirstFreeControlPoint = 3;

// Every cost term below is a pure function of the control points and immutable data. It
// returns the term's (unweighted) value and, when `gradient` is not null, ADDS scale * dJ/dq
// to it (same shape as q, gradients of the fixed columns included; the optimiser ignores them).
// Sizes are checked (std::invalid_argument).

/// Eq. (7): J_f = sum_{i not 0,1} sum_{j>=3} w_j || q^i_j - q_hat^i_j ||^2, q_hat affine in
/// (q^0_j, q^1_j) (DesiredPositionCoefficients), so the gradient reaches agents 0 and 1. m^2.
/// `point_weights` w_j, one per control point (empty: all 1, the paper's term), let the
/// formation break where the front end squeezed it into a column.
double FormationCost(const Formation& formation, const ControlPoints& q, double scale,
                     ControlPoints* gradient, std::span<const double> point_weights = {});

/// Eq. (8): J_b = sum_{j>=3} w_j (|| q^0_j - q^1_j ||^2 - d_ref^2)^2, d_ref =
/// ReferenceBaseline, w_j as for FormationCost. m^4.
double BaselineCost(const Formation& formation, const ControlPoints& q, double scale,
                    ControlPoints* gradient, std::span<const double> point_weights = {});

/// Eq. (9): elastic band J_s = sum_i sum_{j=3}^{n-2} || 2 q_j - q_{j-1} - q_{j+1} ||^2. m^2.
double SmoothnessCost(const ControlPoints& q, double scale, ControlPoints* gradient);

/// Eq. (10): J_d = sum_i sum_{j=2}^{n-2} g_v(v_j) + sum_{j=1}^{n-3} g_a(a_j), with the velocity
/// and acceleration control points v_j = (q_{j+1} - q_j)/dt, a_j = (v_{j+1} - v_j)/dt and
/// g(x) = (|x|^2 - x_max^2)^2 when |x| > x_max, else 0. (The paper's upper index n-2 for a_j is
/// one past the last acceleration control point; every a_j touching a free q is used.)
double FeasibilityCost(const ControlPoints& q, double dt, double max_velocity,
                       double max_acceleration, double scale, ControlPoints* gradient);

/// Eqs. (11)-(12): J_o = sum_i sum_{j>=3} h(q^i_j), h = (E(q) - D)^2 when E(q) < D, E the
/// distance field (DistanceAndGradient), D = safety_distance (m). m^2.
double ObstacleCost(const DistanceField& map, const ControlPoints& q, double safety_distance,
                    double scale, ControlPoints* gradient);

/// Eq. (13): J_r = sum_{i<j} sum_k r(p^i(t_k), p^j(t_k)), r = (|p^i - p^j|^2 - D_r^2)^2 when
/// |p^i - p^j| < D_r, at t_k = k dt / samples_per_interval, k = 0..(n-3) samples_per_interval.
/// m^4.
double ReciprocalCost(const ControlPoints& q, double dt, double reciprocal_distance,
                      int samples_per_interval, double scale, ControlPoints* gradient);

/// End-point deviation (Eq. (13b) of the paper as fixed in PAPER.md): J_e = sum_i
/// || (q_{n-3} + 4 q_{n-2} + q_{n-1})/6 - p_hat_end^i ||^2 (the uniform spline's end point). m^2.
double EndPointCost(const ControlPoints& q, const std::vector<Eigen::Vector3d>& end_points_W,
                    double scale, ControlPoints* gradient);

/// Weights lambda of Eq. (6). Each >= 0; units make the weighted terms comparable (cost units).
struct FormationCostWeights {
  double formation = 2.0;    ///< lambda_f, on J_f (m^2), >= 0.
  double baseline = 0.3;     ///< lambda_b, on J_b (m^4), >= 0.
  double smoothness = 1.0;   ///< lambda_s, on J_s (m^2), >= 0.
  double feasibility = 1.0;  ///< lambda_d, on J_d, >= 0.
  double obstacle = 60.0;    ///< lambda_o, on J_o (m^2), >= 0.
  double reciprocal = 20.0;  ///< lambda_r, on J_r (m^4), >= 0.
  double end_point = 2.0;    ///< lambda_e, on J_e (m^2), >= 0.
  void Validate() const;     ///< Throws std::invalid_argument naming the bad field.
};

/// Immutable data of one back-end problem.
struct FormationCostProblem {
  const DistanceField* map = nullptr;       ///< The planning UAV's own map; not owned.
  Formation formation;                      ///< Reference formation (agent order of q).
  double dt = 0.3;                          ///< Knot interval, s.
  double max_velocity = 2.5;                ///< v_max of g_v, m/s.
  double max_acceleration = 3.0;            ///< a_max of g_a, m/s^2.
  double safety_distance = 0.8;             ///< D of Eq. (12), m.
  double reciprocal_distance = 1.0;         ///< D_r of Eq. (13), m.
  int reciprocal_samples_per_interval = 2;  ///< Samples t_k per knot interval for J_r.
  std::vector<Eigen::Vector3d> end_points;  ///< p_hat_end^i from the front end, W, m.
  /// w_j of J_f and J_b per control point (empty: all 1).
  std::vector<double> formation_point_weights;
};

/// Every term's unweighted value and the weighted total of Eq. (6).
struct FormationCostBreakdown {
  double formation = 0.0;
  double baseline = 0.0;
  double smoothness = 0.0;
  double feasibility = 0.0;
  double obstacle = 0.0;
  double reciprocal = 0.0;
  double end_point = 0.0;
  double total = 0.0;
};

/// Eq. (6): J = sum of lambda * term. When `gradient` is not null it is resized to q's shape,
/// zeroed and set to dJ/dq. `breakdown` (optional) gets the terms. Any UAV can re-score a
/// candidate on its own map with this.
double EvaluateFormationCost(const FormationCostProblem& problem,
                             const FormationCostWeights& weights, const ControlPoints& q,
                             ControlPoints* gradient, FormationCostBreakdown* breakdown = nullptr);

}  // namespace canopy::planner::formation
