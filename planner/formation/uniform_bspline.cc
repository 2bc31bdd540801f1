#include "planner/formation/uniform_bspline.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"

namespace canopy::planner::formation {

UniformBspline::UniformBspline(Eigen::Matrix3Xd control_points, double dt)
    : control_points_(std::move(control_points)), dt_(dt) {
  CANOPY_REQUIRE(control_points_.cols() >= 4,
                 "control_points needs >= 4 columns, has " << control_points_.cols());
  CANOPY_REQUIRE(dt_ > 0.0 && std::isfinite(dt_), "dt = " << dt_);
  CANOPY_REQUIRE(control_points_.allFinite(), "control_points not finite");
}

const Eigen::Matrix4d& BasisMatrix() {
  static const Eigen::Matrix4d kM = (Eigen::Matrix4d() << 1.0, 4.0, 1.0, 0.0,  //
                                     -3.0, 0.0, 3.0, 0.0,                      //
                                     3.0, -6.0, 3.0, 0.0,                      //
                                     -1.0, 3.0, -3.0, 1.0)
                                        .finished() /
                                    6.0;
  return kM;
}

void BasisWeights(int num_control_points, double dt, double t, int derivative, int* first,
                  Eigen::Vector4d* weights) {
  CANOPY_REQUIRE(num_control_points >= 4, "num_control_points = " << num_control_points);
  CANOPY_REQUIRE(derivative >= 0 && derivative <= 3, "derivative = " << derivative);
  const int num_segments = num_control_points - 3;
  const double s = std::clamp(t / dt, 0.0, static_cast<double>(num_segments));
  const int k = std::min(static_cast<int>(std::floor(s)), num_segments - 1);
  const double u = s - k;
  Eigen::RowVector4d powers = Eigen::RowVector4d::Zero();
  switch (derivative) {
    case 0:
      powers << 1.0, u, u * u, u * u * u;
      break;
    case 1:
      powers << 0.0, 1.0, 2.0 * u, 3.0 * u * u;
      break;
    case 2:
      powers << 0.0, 0.0, 2.0, 6.0 * u;
      break;
    default:
      powers << 0.0, 0.0, 0.0, 6.0;
      break;
  }
  *first = k;
  *weights = (powers * BasisMatrix()).transpose() / std::pow(dt, derivative);
}

Eigen::Vector3d UniformBspline::Evaluate(double t, int derivative) const {
  int first = 0;
  Eigen::Vector4d w;
  BasisWeights(num_control_points(), dt_, t, derivative, &first, &w);
  return control_points_.middleCols<4>(first) * w;
}

Eigen::Matrix3Xd UniformBspline::DerivativeControlPoints(int order) const {
  CANOPY_REQUIRE(order >= 1 && order <= 3, "order = " << order);
  Eigen::Matrix3Xd d = control_points_;
  for (int o = 0; o < order; ++o) {
    const Eigen::Index m = d.cols() - 1;
    d = ((d.rightCols(m) - d.leftCols(m)) / dt_).eval();
  }
  return d;
}

Eigen::MatrixXd SampleMatrix(int num_control_points, double dt, const std::vector<double>& times) {
  Eigen::MatrixXd s =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(times.size()), num_control_points);
  for (size_t k = 0; k < times.size(); ++k) {
    int first = 0;
    Eigen::Vector4d w;
    BasisWeights(num_control_points, dt, times[k], 0, &first, &w);
    s.block<1, 4>(static_cast<Eigen::Index>(k), first) = w.transpose();
  }
  return s;
}

Eigen::Matrix3d StartControlPoints(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
                                   const Eigen::Vector3d& a_W, double dt) {
  CANOPY_REQUIRE(dt > 0.0, "dt = " << dt);
  const Eigen::Vector3d q1 = p_W - a_W * dt * dt / 6.0;
  Eigen::Matrix3d q;
  q.col(0) = q1 - v_W * dt + a_W * dt * dt / 2.0;
  q.col(1) = q1;
  q.col(2) = q1 + v_W * dt + a_W * dt * dt / 2.0;
  return q;
}

}  // namespace canopy::planner::formation
