#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace canopy::render {

/// One quadrotor as drawn: pose, rotor speeds and state. Frames W (ENU) and B (FLU).
struct UavPose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();                   ///< Body origin in W, m.
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();        ///< Attitude, B in W.
  std::array<double, 4> rotor_speeds = {0.0, 0.0, 0.0, 0.0};       ///< rad/s, spin of each disc.
  int colour_index = 0;   ///< Index into the palette (see UavColour), >= 0.
  bool crashed = false;   ///< Drawn dark grey when true.
};

/// A field-of-view triangle on the horizontal plane through the camera (the paper's 2-D FOV,
/// Figs. 5-6), optionally drawn as a full 3-D frustum. Frame W.
struct FovTriangle {
  int agent = 0;                                            ///< Owning UAV (colour index).
  Eigen::Vector3d apex_W = Eigen::Vector3d::Zero();         ///< Camera centre, m.
  Eigen::Vector3d far_left_W = Eigen::Vector3d::Zero();     ///< Far corner, same z as apex, m.
  Eigen::Vector3d far_right_W = Eigen::Vector3d::Zero();    ///< Far corner, same z as apex, m.
  /// Half of the frustum's vertical extent at the far edge, m, >= 0; 0 draws a flat triangle.
  double far_half_height = 0.0;
};

/// FOV triangle of a camera at `apex_W` looking along `yaw` (rad, about W z) with horizontal
/// field of view `horizontal_fov` (rad), range `range` (m) and vertical field of view
/// `vertical_fov` (rad, 0 for a flat triangle).
FovTriangle MakeFovTriangle(int agent, const Eigen::Vector3d& apex_W, double yaw,
                            double horizontal_fov, double range, double vertical_fov = 0.0);

/// A Gaussian of the perception map, drawn as its n-sigma ellipsoid (RenderOptions::gmm_sigma).
struct Ellipsoid {
  Eigen::Vector3d mean_W = Eigen::Vector3d::Zero();            ///< m.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();    ///< m^2, symmetric PSD.
  int agent = 0;                                               ///< Colour index.
};

/// Text overlay, drawn with OpenCV after read-back. Absent numbers are not drawn.
struct HudInfo {
  double sim_time = 0.0;                    ///< s.
  std::optional<double> speed;              ///< Formation mean speed, m/s.
  std::optional<double> e_dist;             ///< Formation distance error (PAPER.md), m.
  std::optional<double> overlap_rate;       ///< FOV overlap rate, [0, 1].
  std::string state;                        ///< e.g. "flying", "success", "crashed".
};

/// Everything dynamic in one rendered frame, as plain data.
struct SceneFrame {
  double t = 0.0;                                           ///< Sim time, s (spins rotors).
  std::vector<UavPose> uavs;
  std::vector<std::vector<Eigen::Vector3d>> planned;        ///< Per UAV planned polyline, W, m.
  std::vector<std::vector<Eigen::Vector3d>> trails;         ///< Per UAV executed polyline, W, m.
  std::vector<FovTriangle> fovs;
  std::vector<Ellipsoid> gmm;                               ///< Optional map Gaussians.
  std::optional<Eigen::Vector3d> goal_W;                    ///< Drawn as a marker, m.
  HudInfo hud;
};

/// Palette colour of UAV `index` (wraps around), RGB in [0, 1].
Eigen::Vector3d UavColour(int index);

}  // namespace canopy::render
