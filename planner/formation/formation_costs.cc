#include "planner/formation/formation_costs.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/check.h"
#include "planner/formation/uniform_bspline.h"

namespace canopy::planner::formation {
namespace {

// Returns n, the common number of control points, after checking q and gradient shapes.
int CheckShapes(const ControlPoints& q, const ControlPoints* gradient, const char* caller) {
  if (q.empty() || q.front().cols() < 4) {
    throw std::invalid_argument(std::string(caller) + ": q needs >= 1 agent with >= 4 points");
  }
  const Eigen::Index n = q.front().cols();
  for (const Eigen::Matrix3Xd& qi : q) {
    if (qi.cols() != n) {
      throw std::invalid_argument(std::string(caller) + ": agents have different point counts");
    }
  }
  if (gradient != nullptr) {
    if (gradient->size() != q.size()) {
      throw std::invalid_argument(std::string(caller) + ": gradient has the wrong agent count");
    }
    for (const Eigen::Matrix3Xd& gi : *gradient) {
      if (gi.cols() != n) throw std::invalid_argument(std::string(caller) + ": gradient shape");
    }
  }
  return static_cast<int>(n);
}

// g(x) = (|x|^2 - limit^2)^2 for |x| > limit; returns g and sets dg/dx.
double LimitPenalty(const Eigen::Vector3d& x, double limit, Eigen::Vector3d* dg) {
  const double excess = x.squaredNorm() - limit * limit;
  if (excess <= 0.0) {
    dg->setZero();
    return 0.0;
  }
  *dg = 4.0 * excess * x;
  return excess * excess;
}

}  // namespace

void FormationCostWeights::Validate() const {
  const std::pair<const char*, double> fields[] = {
      {"formation", formation},     {"baseline", baseline}, {"smoothness", smoothness},
      {"feasibility", feasibility}, {"obstacle", obstacle}, {"reciprocal", reciprocal},
      {"end_point", end_point}};
  for (const auto& [name, value] : fields) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string("FormationCostWeights::Validate: ") + name + " = " +
                                  std::to_string(value));
    }
  }
}

namespace {
void CheckPointWeights(std::span<const double> w, int n, const char* who) {
  if (w.empty()) return;
  CANOPY_REQUIRE(static_cast<int>(w.size()) == n,
                 who << ": " << w.size() << " point weights for " << n << " control points");
  for (double x : w) CANOPY_REQUIRE(std::isfinite(x) && x >= 0.0, who << ": point weight " << x);
}
}  // namespace

// Eq. (7), Peng et al.
double FormationCost(const Formation& formation, const ControlPoints& q, double scale,
                     ControlPoints* gradient, std::span<const double> point_weights) {
  const int n = CheckShapes(q, gradient, "FormationCost");
  CANOPY_REQUIRE(static_cast<int>(q.size()) == formation.num_agents(),
                 "q has " << q.size() << " agents, formation " << formation.num_agents());
  CheckPointWeights(point_weights, n, "FormationCost");
  const int a0 = formation.agent0;
  const int a1 = formation.agent1;
  double cost = 0.0;
  for (int i = 0; i < formation.num_agents(); ++i) {
    if (i == a0 || i == a1) continue;
    const DesiredPositionMap map = DesiredPositionCoefficients(formation, i);
    for (int j = kFirstFreeControlPoint; j < n; ++j) {
      Eigen::Matrix<double, 6, 1> base;
      base << q[a0].col(j), q[a1].col(j);
      const Eigen::Vector3d r = q[i].col(j) - (map.coefficients * base + map.offset);
      const double w = point_weights.empty() ? 1.0 : point_weights[static_cast<size_t>(j)];
      cost += w * r.squaredNorm();
      if (gradient != nullptr) {
        (*gradient)[i].col(j) += scale * w * 2.0 * r;
        const Eigen::Matrix<double, 6, 1> g_base =
            -2.0 * scale * w * map.coefficients.transpose() * r;
        (*gradient)[a0].col(j) += g_base.head<3>();
        (*gradient)[a1].col(j) += g_base.tail<3>();
      }
    }
  }
  return cost;
}

// Eq. (8), Peng et al.
double BaselineCost(const Formation& formation, const ControlPoints& q, double scale,
                    ControlPoints* gradient, std::span<const double> point_weights) {
  const int n = CheckShapes(q, gradient, "BaselineCost");
  CANOPY_REQUIRE(static_cast<int>(q.size()) == formation.num_agents(),
                 "q has " << q.size() << " agents, formation " << formation.num_agents());
  CheckPointWeights(point_weights, n, "BaselineCost");
  const double d_ref = ReferenceBaseline(formation);
  const int a0 = formation.agent0;
  const int a1 = formation.agent1;
  double cost = 0.0;
  for (int j = kFirstFreeControlPoint; j < n; ++j) {
    const Eigen::Vector3d d = q[a0].col(j) - q[a1].col(j);
    const double e = d.squaredNorm() - d_ref * d_ref;
    const double w = point_weights.empty() ? 1.0 : point_weights[static_cast<size_t>(j)];
    cost += w * e * e;
    if (gradient != nullptr) {
      (*gradient)[a0].col(j) += scale * w * 4.0 * e * d;
      (*gradient)[a1].col(j) -= scale * w * 4.0 * e * d;
    }
  }
  return cost;
}

// Eq. (9), Peng et al. (elastic band, Zhou et al. 2019).
double SmoothnessCost(const ControlPoints& q, double scale, ControlPoints* gradient) {
  const int n = CheckShapes(q, gradient, "SmoothnessCost");
  double cost = 0.0;
  for (size_t i = 0; i < q.size(); ++i) {
    for (int j = kFirstFreeControlPoint; j <= n - 2; ++j) {
      const Eigen::Vector3d s = 2.0 * q[i].col(j) - q[i].col(j - 1) - q[i].col(j + 1);
      cost += s.squaredNorm();
      if (gradient != nullptr) {
        (*gradient)[i].col(j) += scale * 4.0 * s;
        (*gradient)[i].col(j - 1) -= scale * 2.0 * s;
        (*gradient)[i].col(j + 1) -= scale * 2.0 * s;
      }
    }
  }
  return cost;
}

// Eq. (10), Peng et al.
double FeasibilityCost(const ControlPoints& q, double dt, double max_velocity,
                       double max_acceleration, double scale, ControlPoints* gradient) {
  const int n = CheckShapes(q, gradient, "FeasibilityCost");
  CANOPY_REQUIRE(dt > 0.0 && max_velocity > 0.0 && max_acceleration > 0.0,
                 "dt = " << dt << ", max_velocity = " << max_velocity
                         << ", max_acceleration = " << max_acceleration);
  const double inv_dt = 1.0 / dt;
  const double inv_dt2 = inv_dt * inv_dt;
  double cost = 0.0;
  Eigen::Vector3d dg;
  for (size_t i = 0; i < q.size(); ++i) {
    for (int j = 2; j <= n - 2; ++j) {
      const Eigen::Vector3d v = (q[i].col(j + 1) - q[i].col(j)) * inv_dt;
      cost += LimitPenalty(v, max_velocity, &dg);
      if (gradient != nullptr) {
        (*gradient)[i].col(j + 1) += scale * inv_dt * dg;
        (*gradient)[i].col(j) -= scale * inv_dt * dg;
      }
    }
    for (int j = 1; j <= n - 3; ++j) {
      const Eigen::Vector3d a = (q[i].col(j + 2) - 2.0 * q[i].col(j + 1) + q[i].col(j)) * inv_dt2;
      cost += LimitPenalty(a, max_acceleration, &dg);
      if (gradient != nullptr) {
        (*gradient)[i].col(j + 2) += scale * inv_dt2 * dg;
        (*gradient)[i].col(j + 1) -= scale * 2.0 * inv_dt2 * dg;
        (*gradient)[i].col(j) += scale * inv_dt2 * dg;
      }
    }
  }
  return cost;
}

// Eqs. (11)-(12), Peng et al.
double ObstacleCost(const DistanceField& map, const ControlPoints& q, double safety_distance,
                    double scale, ControlPoints* gradient) {
  const int n = CheckShapes(q, gradient, "ObstacleCost");
  double cost = 0.0;
  Eigen::Vector3d grad_e;
  for (size_t i = 0; i < q.size(); ++i) {
    for (int j = kFirstFreeControlPoint; j < n; ++j) {
      const double e = map.DistanceAndGradient(q[i].col(j), &grad_e);
      if (e >= safety_distance) continue;
      const double d = e - safety_distance;
      cost += d * d;
      if (gradient != nullptr) (*gradient)[i].col(j) += scale * 2.0 * d * grad_e;
    }
  }
  return cost;
}

namespace {
// The basis weights at the reciprocal cost's samples depend on the spline's size, dt and the
// sampling only, which stay the same through an optimisation: computed once per such set (per
// thread) instead of per evaluation. The same weights either way.
struct SampleWeights {
  int num_control_points = -1;
  double dt = 0.0;
  int samples_per_interval = 0;
  std::vector<int> first;
  std::vector<Eigen::Vector4d> w;
};

const SampleWeights& WeightsAtSamples(int n, double dt, int samples_per_interval) {
  thread_local SampleWeights cache;
  if (cache.num_control_points != n || cache.dt != dt ||
      cache.samples_per_interval != samples_per_interval) {
    const int num_samples = (n - 3) * samples_per_interval + 1;
    cache.first.resize(static_cast<std::size_t>(num_samples));
    cache.w.resize(static_cast<std::size_t>(num_samples));
    for (int k = 0; k < num_samples; ++k) {
      BasisWeights(n, dt, dt * k / samples_per_interval, 0, &cache.first[k], &cache.w[k]);
    }
    cache.num_control_points = n;
    cache.dt = dt;
    cache.samples_per_interval = samples_per_interval;
  }
  return cache;
}
}  // namespace

// Eq. (13), Peng et al.
double ReciprocalCost(const ControlPoints& q, double dt, double reciprocal_distance,
                      int samples_per_interval, double scale, ControlPoints* gradient) {
  const int n = CheckShapes(q, gradient, "ReciprocalCost");
  CANOPY_REQUIRE(dt > 0.0 && reciprocal_distance > 0.0 && samples_per_interval >= 1,
                 "dt = " << dt << ", reciprocal_distance = " << reciprocal_distance
                         << ", samples_per_interval = " << samples_per_interval);
  const int num_agents = static_cast<int>(q.size());
  const int num_samples = (n - 3) * samples_per_interval + 1;
  const double d_r2 = reciprocal_distance * reciprocal_distance;
  std::vector<Eigen::Vector3d> p(num_agents);
  double cost = 0.0;
  const SampleWeights& weights = WeightsAtSamples(n, dt, samples_per_interval);
  for (int k = 0; k < num_samples; ++k) {
    const int first = weights.first[static_cast<std::size_t>(k)];
    const Eigen::Vector4d& w = weights.w[static_cast<std::size_t>(k)];
    for (int i = 0; i < num_agents; ++i) p[i] = q[i].middleCols<4>(first) * w;
    for (int a = 0; a < num_agents; ++a) {
      for (int b = a + 1; b < num_agents; ++b) {
        const Eigen::Vector3d d = p[a] - p[b];
        const double d2 = d.squaredNorm();
        if (d2 >= d_r2) continue;
        const double e = d2 - d_r2;
        cost += e * e;
        if (gradient != nullptr) {
          const Eigen::Vector3d g = scale * 4.0 * e * d;
          (*gradient)[a].middleCols<4>(first) += g * w.transpose();
          (*gradient)[b].middleCols<4>(first) -= g * w.transpose();
        }
      }
    }
  }
  return cost;
}

// End-point deviation, PAPER.md section 3 (uniform spline end point).
double EndPointCost(const ControlPoints& q, const std::vector<Eigen::Vector3d>& end_points_W,
                    double scale, ControlPoints* gradient) {
  const int n = CheckShapes(q, gradient, "EndPointCost");
  CANOPY_REQUIRE(end_points_W.size() == q.size(),
                 "end_points_W has " << end_points_W.size() << " entries for " << q.size());
  double cost = 0.0;
  for (size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector3d e =
        (q[i].col(n - 3) + 4.0 * q[i].col(n - 2) + q[i].col(n - 1)) / 6.0 - end_points_W[i];
    cost += e.squaredNorm();
    if (gradient != nullptr) {
      const Eigen::Vector3d g = scale * 2.0 * e / 6.0;
      (*gradient)[i].col(n - 3) += g;
      (*gradient)[i].col(n - 2) += 4.0 * g;
      (*gradient)[i].col(n - 1) += g;
    }
  }
  return cost;
}

double EvaluateFormationCost(const FormationCostProblem& problem,
                             const FormationCostWeights& weights, const ControlPoints& q,
                             ControlPoints* gradient, FormationCostBreakdown* breakdown) {
  CANOPY_REQUIRE(problem.map != nullptr, "problem.map is null");
  if (gradient != nullptr) {
    gradient->resize(q.size());
    for (size_t i = 0; i < q.size(); ++i) gradient->at(i).setZero(3, q[i].cols());
  }
  FormationCostBreakdown b;
  b.formation = FormationCost(problem.formation, q, weights.formation, gradient,
                              problem.formation_point_weights);
  b.baseline = BaselineCost(problem.formation, q, weights.baseline, gradient,
                            problem.formation_point_weights);
  b.smoothness = SmoothnessCost(q, weights.smoothness, gradient);
  b.feasibility = FeasibilityCost(q, problem.dt, problem.max_velocity, problem.max_acceleration,
                                  weights.feasibility, gradient);
  b.obstacle = ObstacleCost(*problem.map, q, problem.safety_distance, weights.obstacle, gradient);
  b.reciprocal =
      ReciprocalCost(q, problem.dt, problem.reciprocal_distance,
                     problem.reciprocal_samples_per_interval, weights.reciprocal, gradient);
  b.end_point = EndPointCost(q, problem.end_points, weights.end_point, gradient);
  b.total = weights.formation * b.formation + weights.baseline * b.baseline +
            weights.smoothness * b.smoothness + weights.feasibility * b.feasibility +
            weights.obstacle * b.obstacle + weights.reciprocal * b.reciprocal +
            weights.end_point * b.end_point;
  if (breakdown != nullptr) *breakdown = b;
  return b.total;
}

}  // namespace canopy::planner::formation
