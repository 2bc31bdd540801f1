#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "planner/active_sensing/dpso.h"
#include "planner/active_sensing/fov_geometry.h"
#include "planner/active_sensing/perception.h"

namespace canopy::planner::active_sensing {

/// Weights of the yaw cost J = l1 f_ol + l2 f_v - l3 f_pv + l4 f_s (Eq. (4), Peng et al.), plus our
/// l5 f_tr (on by default) and l6 f_vb (off by default), applied to normalised terms so that the
/// defaults weigh them comparably:
/// - f_ol / A: A = one FOV triangle's area, so 1 = one full triangle of overlap (ordered pairs:
///   two identical triangles give 2);
/// - f_v, f_s: rad^2 as they are;
/// - f_pv / (n ln 2): n = FrustumCellTable::MeanCellsInFrustum, so 1 = one frustum of unknown
/// cells. With these, turning one UAV by 30 deg costs 0.27 rad^2 of f_v, and the same turn
/// typically changes f_ol / A and f_pv / (n ln 2) by 0.1 to 1.
struct YawCostWeights {
  double overlap = 1.0;     ///< l1, per triangle area of overlap (normalised f_ol), >= 0.
  double velocity = 1.5;    ///< l2, per rad^2 of f_v, >= 0 (the paper's weights are not
                            ///< published; lower lets the cameras turn away from where the
                            ///< agents fly).
  double perception = 1.0;  ///< l3, per frustum of unknown cells (normalised f_pv), >= 0.
  double smoothness = 0.1;  ///< l4, per rad^2 of f_s, >= 0.
  /// l5, per triangle area of f_tr (normalised as f_ol), >= 0: the overlap of the yaws halfway
  /// from Theta_{k-1} to Theta_k. The paper scores the overlap at the decisions only, and the yaw
  /// flown between two decisions that both overlap little can sweep the cameras across each
  /// other; with reachable yaws the halfway yaws are those flown. 0: the paper's J.
  double transition_overlap = 1.0;
  /// l6, per rad^2 of f_vb, >= 0: a UAV's path ahead (the point view_distance along its heading)
  /// that no camera of the swarm has in view, by the angle it lies outside the nearest FOV less
  /// view_margin. Any UAV's map stops the swarm for an obstacle on any UAV's path, so a path need
  /// not be in its own camera's view but in some camera's: the cameras may fan out as far as their
  /// neighbours cover for them. Off by default: with f_tr it lowers the overlap, but a neighbour
  /// covers a path in a sharp turn less well than the UAV's own camera (docs/results.md).
  double view_band = 0.0;
  double view_margin = 0.0;    ///< rad, in [0, pi): see view_band.
  double view_distance = 2.0;  ///< m, > 0 and below the camera's max_depth: see view_band.
  void Validate() const;       ///< Throws std::invalid_argument naming the bad field.
};

/// f_ol = sum over ordered pairs i != j of IntersectionArea(T_i, T_j), m^2 (Eq. (4)). Ordered pairs
/// count every unordered pair twice. `use_boost` selects IntersectionAreaBoost (the paper's way).
double OverlapCost(std::span<const FovTriangle> triangles, bool use_boost = false);

/// OverlapCost (clipping) with its analytic gradient with respect to each triangle's yaw (rotation
/// about its apex), m^2/rad; `gradient` is resized to triangles.size().
double OverlapCostAndGradient(std::span<const FovTriangle> triangles,
                              std::vector<double>* gradient);

/// Velocity heading of each UAV, rad: atan2(v_y, v_x), and whether it is used: the horizontal
/// speed is at least `min_speed` (m/s). Inputs v_W in m/s, W.
struct VelocityHeadings {
  std::vector<double> heading;  ///< rad, [-pi, pi).
  std::vector<bool> active;     ///< false: the UAV is slower than min_speed, f_v ignores it.
};
VelocityHeadings CalcVelocityHeadings(std::span<const Eigen::Vector3d> v_W, double min_speed);

/// f_v = sum over active i of wrap(theta_i - heading_i)^2, rad^2 (Eq. (4)). `gradient` (optional,
/// resized to theta.size()) gets 2 wrap(theta_i - heading_i) for active UAVs, 0 otherwise.
double VelocityCost(std::span<const double> theta, const VelocityHeadings& headings,
                    std::vector<double>* gradient = nullptr);

/// Where each UAV's path ahead lies as the swarm's cameras see it: for every UAV i whose heading is
/// active, the point `distance` along its heading, and its bearing from every camera j (i itself
/// included) within `max_depth` of it.
struct PathViews {
  std::vector<int> viewer;         ///< j of each view.
  std::vector<double> bearing;     ///< Bearing of i's point from camera j, rad, W.
  std::vector<std::size_t> first;  ///< Views of UAV i: [first[i], first[i + 1]); size n + 1.
};
PathViews MakePathViews(std::span<const Eigen::Vector3d> p_W, const VelocityHeadings& headings,
                        double distance, double max_depth);

/// f_vb = sum over the UAVs with views of min_j max(0, |wrap(bearing_ij - theta_j)| -
/// half_width)^2, rad^2: how far each path point lies outside the nearest camera's horizontal FOV
/// (half angle half_width). `gradient` gets d f_vb / d theta (through each minimising camera) when
/// not null.
double PathViewCost(std::span<const double> theta, const PathViews& views, double half_width,
                    std::vector<double>* gradient = nullptr);

/// f_s = || wrap(Theta_k - Theta_{k-1}) ||^2, rad^2 (Eq. (4)); `gradient` gets
/// 2 wrap(theta_i - previous_i).
double SmoothnessCost(std::span<const double> theta, std::span<const double> previous,
                      std::vector<double>* gradient = nullptr);

/// f_pv = sum_i PerceptionValue_i(theta_i), nats (Eq. (4)), from each UAV's cache; `gradient`
/// gets the slope of each cache's interpolant.
double PerceptionCost(std::span<const double> theta, std::span<const PerceptionCache> caches,
                      std::vector<double>* gradient = nullptr);

/// The raw terms and J at one Theta.
struct YawCostTerms {
  double overlap = 0.0;     ///< f_ol, m^2.
  double velocity = 0.0;    ///< f_v, rad^2.
  double perception = 0.0;  ///< f_pv, nats.
  double smoothness = 0.0;  ///< f_s, rad^2.
  double transition = 0.0;  ///< f_tr, m^2: f_ol of the yaws halfway from Theta_{k-1}.
  double view_band = 0.0;   ///< f_vb, rad^2.
  double total = 0.0;       ///< J, dimensionless (normalised, weighted).
};

/// Eq. (4) at one time t_k for N UAVs: immutable problem data (camera positions, velocity
/// headings, Theta_{k-1}, perception caches, weights). Evaluate is a pure function of Theta.
class YawCostProblem final : public DpsoObjective {
 public:
  /// `p_C_W[i]`: UAV i's camera position at t_k (m, W); `previous_yaw`: Theta_{k-1} (rad);
  /// `caches[i]`: BuildPerceptionCache at p_C_W[i]; `mean_frustum_cells`: the f_pv normaliser
  /// (FrustumCellTable::MeanCellsInFrustum, > 0). Throws std::invalid_argument on size mismatches
  /// or bad values.
  YawCostProblem(std::vector<Eigen::Vector3d> p_C_W, VelocityHeadings headings,
                 std::vector<double> previous_yaw, std::vector<PerceptionCache> caches,
                 const CameraFrustum& camera, double mean_frustum_cells,
                 const YawCostWeights& weights, bool use_boost_overlap = false);

  int dimension() const override { return static_cast<int>(p_C_W_.size()); }
  double Evaluate(std::span<const double> theta) const override;
  YawCostTerms EvaluateTerms(std::span<const double> theta) const;
  /// J and its analytic gradient dJ/dTheta (clipped overlap; the perception cache's interpolant).
  double EvaluateWithGradient(std::span<const double> theta, std::vector<double>* gradient) const;

  const std::vector<Eigen::Vector3d>& p_C_W() const { return p_C_W_; }
  const VelocityHeadings& headings() const { return headings_; }
  const std::vector<double>& previous_yaw() const { return previous_yaw_; }
  const std::vector<PerceptionCache>& caches() const { return caches_; }
  const CameraFrustum& camera() const { return camera_; }

 private:
  std::vector<Eigen::Vector3d> p_C_W_;
  VelocityHeadings headings_;
  std::vector<double> previous_yaw_;
  std::vector<PerceptionCache> caches_;
  CameraFrustum camera_;
  YawCostWeights weights_;
  bool use_boost_overlap_;
  double overlap_scale_;     // 1 / triangle area.
  double perception_scale_;  // 1 / (mean frustum cells ln 2).
  double view_half_width_;   // half FOV less view_margin, rad, >= 0.
  PathViews path_views_;     // MakePathViews, when view_band > 0.
};

}  // namespace canopy::planner::active_sensing
