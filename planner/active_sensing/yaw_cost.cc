#include "planner/active_sensing/yaw_cost.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include "common/angles.h"
#include "common/check.h"

namespace canopy::planner::active_sensing {
namespace {

// Up to kStackUavs UAVs, per-UAV scratch of the overlap term lives on the stack: the cost is
// evaluated 800 times per DPSO run.
constexpr std::size_t kStackUavs = 32;
template <class T>
class SwarmScratch {
 public:
  explicit SwarmScratch(std::size_t size) : size_(size) {
    if (size > kStackUavs) on_heap_.resize(size);
  }
  std::span<T> span() { return {size_ > kStackUavs ? on_heap_.data() : on_stack_.data(), size_}; }

 private:
  std::size_t size_;
  std::array<T, kStackUavs> on_stack_;
  std::vector<T> on_heap_;
};

// Ordered-pair overlap of the triangles at theta.
double OverlapOfYaws(std::span<const Eigen::Vector3d> p_W, std::span<const double> theta,
                     const CameraFrustum& camera, bool use_boost) {
  SwarmScratch<FovTriangle> scratch(p_W.size());
  const std::span<FovTriangle> triangles = scratch.span();
  for (std::size_t i = 0; i < p_W.size(); ++i) {
    triangles[i] =
        MakeFovTriangle(p_W[i].head<2>(), theta[i], camera.horizontal_fov, camera.max_depth);
  }
  return OverlapCost(triangles, use_boost);
}

// The UAVs' FOV triangles at the yaws `theta` (on the heap: the gradient path, not the DPSO's).
std::vector<FovTriangle> TrianglesOfYaws(std::span<const Eigen::Vector3d> p_W,
                                         std::span<const double> theta,
                                         const CameraFrustum& camera) {
  std::vector<FovTriangle> triangles;
  triangles.reserve(theta.size());
  for (std::size_t i = 0; i < theta.size(); ++i) {
    triangles.push_back(
        MakeFovTriangle(p_W[i].head<2>(), theta[i], camera.horizontal_fov, camera.max_depth));
  }
  return triangles;
}

// The yaws halfway from `previous` to `theta`, each along the shorter way round.
void HalfwayYaws(std::span<const double> theta, std::span<const double> previous,
                 std::span<double> halfway) {
  for (std::size_t i = 0; i < theta.size(); ++i) {
    halfway[i] = WrapAngle(previous[i] + 0.5 * WrapAngle(theta[i] - previous[i]));
  }
}

}  // namespace

void YawCostWeights::Validate() const {
  CANOPY_REQUIRE(std::isfinite(overlap) && overlap >= 0.0, "overlap must be >= 0, got " << overlap);
  CANOPY_REQUIRE(std::isfinite(velocity) && velocity >= 0.0,
                 "velocity must be >= 0, got " << velocity);
  CANOPY_REQUIRE(std::isfinite(perception) && perception >= 0.0,
                 "perception must be >= 0, got " << perception);
  CANOPY_REQUIRE(std::isfinite(smoothness) && smoothness >= 0.0,
                 "smoothness must be >= 0, got " << smoothness);
  CANOPY_REQUIRE(std::isfinite(transition_overlap) && transition_overlap >= 0.0,
                 "transition_overlap must be >= 0, got " << transition_overlap);
  CANOPY_REQUIRE(std::isfinite(view_band) && view_band >= 0.0,
                 "view_band must be >= 0, got " << view_band);
  CANOPY_REQUIRE(std::isfinite(view_margin) && view_margin >= 0.0 && view_margin < std::numbers::pi,
                 "view_margin must be in [0, pi) rad, got " << view_margin);
  CANOPY_REQUIRE(std::isfinite(view_distance) && view_distance > 0.0,
                 "view_distance must be > 0 m, got " << view_distance);
}

double OverlapCost(std::span<const FovTriangle> triangles, bool use_boost) {
  double unordered = 0.0;
  if (use_boost) {
    for (std::size_t i = 0; i < triangles.size(); ++i) {
      for (std::size_t j = i + 1; j < triangles.size(); ++j) {
        unordered += IntersectionAreaBoost(triangles[i], triangles[j]);
      }
    }
    return 2.0 * unordered;  // Eq. (4): sum over i != j, each pair twice.
  }
  // Each triangle's orientation and disc once, not once per pair.
  SwarmScratch<PreparedTriangle> scratch(triangles.size());
  const std::span<PreparedTriangle> prepared = scratch.span();
  for (std::size_t i = 0; i < triangles.size(); ++i) prepared[i] = PrepareTriangle(triangles[i]);
  for (std::size_t i = 0; i < prepared.size(); ++i) {
    for (std::size_t j = i + 1; j < prepared.size(); ++j) {
      unordered += IntersectionArea(prepared[i], prepared[j]);
    }
  }
  return 2.0 * unordered;
}

double OverlapCostAndGradient(std::span<const FovTriangle> triangles,
                              std::vector<double>* gradient) {
  CANOPY_REQUIRE(gradient != nullptr, "gradient must not be null");
  gradient->assign(triangles.size(), 0.0);
  double unordered = 0.0;
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (std::size_t j = i + 1; j < triangles.size(); ++j) {
      double d_i = 0.0;
      double d_j = 0.0;
      unordered += IntersectionAreaAndYawGradient(triangles[i], triangles[j], &d_i, &d_j);
      (*gradient)[i] += 2.0 * d_i;
      (*gradient)[j] += 2.0 * d_j;
    }
  }
  return 2.0 * unordered;
}

VelocityHeadings CalcVelocityHeadings(std::span<const Eigen::Vector3d> v_W, double min_speed) {
  CANOPY_REQUIRE(std::isfinite(min_speed) && min_speed >= 0.0,
                 "min_speed must be >= 0 m/s, got " << min_speed);
  VelocityHeadings out;
  out.heading.resize(v_W.size(), 0.0);
  out.active.resize(v_W.size(), false);
  for (std::size_t i = 0; i < v_W.size(); ++i) {
    CANOPY_REQUIRE(v_W[i].allFinite(), "v_W[" << i << "] must be finite");
    const double speed = v_W[i].head<2>().norm();
    out.active[i] = speed >= min_speed && speed > 0.0;
    out.heading[i] = out.active[i] ? WrapAngle(std::atan2(v_W[i].y(), v_W[i].x())) : 0.0;
  }
  return out;
}

double VelocityCost(std::span<const double> theta, const VelocityHeadings& headings,
                    std::vector<double>* gradient) {
  CANOPY_REQUIRE(headings.heading.size() == theta.size() && headings.active.size() == theta.size(),
                 "headings size " << headings.heading.size() << " != theta size " << theta.size());
  if (gradient != nullptr) gradient->assign(theta.size(), 0.0);
  double cost = 0.0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    if (!headings.active[i]) continue;
    const double e = WrapAngle(theta[i] - headings.heading[i]);
    cost += e * e;
    if (gradient != nullptr) (*gradient)[i] = 2.0 * e;
  }
  return cost;
}

PathViews MakePathViews(std::span<const Eigen::Vector3d> p_W, const VelocityHeadings& headings,
                        double distance, double max_depth) {
  CANOPY_REQUIRE(headings.heading.size() == p_W.size() && headings.active.size() == p_W.size(),
                 "headings size " << headings.heading.size() << " != " << p_W.size());
  CANOPY_REQUIRE(std::isfinite(distance) && distance > 0.0 && distance < max_depth,
                 "distance must be in (0, max_depth = " << max_depth << ") m, got " << distance);
  PathViews views;
  views.first.push_back(0);
  for (std::size_t i = 0; i < p_W.size(); ++i) {
    if (headings.active[i]) {
      const Eigen::Vector2d point =
          p_W[i].head<2>() +
          distance * Eigen::Vector2d(std::cos(headings.heading[i]), std::sin(headings.heading[i]));
      for (std::size_t j = 0; j < p_W.size(); ++j) {
        const Eigen::Vector2d d = point - p_W[j].head<2>();
        if (d.norm() > max_depth) continue;
        views.viewer.push_back(static_cast<int>(j));
        views.bearing.push_back(std::atan2(d.y(), d.x()));
      }
    }
    views.first.push_back(views.viewer.size());
  }
  return views;
}

double PathViewCost(std::span<const double> theta, const PathViews& views, double half_width,
                    std::vector<double>* gradient) {
  CANOPY_REQUIRE(views.first.size() == theta.size() + 1,
                 "views hold " << views.first.size() - 1 << " UAVs, theta " << theta.size());
  if (gradient != nullptr) gradient->assign(theta.size(), 0.0);
  double cost = 0.0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    if (views.first[i] == views.first[i + 1]) continue;
    double best = std::numeric_limits<double>::infinity();
    double best_e = 0.0;
    std::size_t best_j = 0;
    for (std::size_t v = views.first[i]; v < views.first[i + 1]; ++v) {
      const std::size_t j = static_cast<std::size_t>(views.viewer[v]);
      const double e = WrapAngle(views.bearing[v] - theta[j]);
      const double beyond = std::max(0.0, std::abs(e) - half_width);
      if (beyond < best) {
        best = beyond;
        best_e = e;
        best_j = j;
      }
    }
    cost += best * best;
    // d|e| / d theta_j = -sign(e).
    if (gradient != nullptr && best > 0.0) {
      (*gradient)[best_j] += -2.0 * best * (best_e > 0.0 ? 1.0 : -1.0);
    }
  }
  return cost;
}

double SmoothnessCost(std::span<const double> theta, std::span<const double> previous,
                      std::vector<double>* gradient) {
  CANOPY_REQUIRE(previous.size() == theta.size(),
                 "previous size " << previous.size() << " != theta size " << theta.size());
  if (gradient != nullptr) gradient->assign(theta.size(), 0.0);
  double cost = 0.0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    const double e = WrapAngle(theta[i] - previous[i]);
    cost += e * e;
    if (gradient != nullptr) (*gradient)[i] = 2.0 * e;
  }
  return cost;
}

double PerceptionCost(std::span<const double> theta, std::span<const PerceptionCache> caches,
                      std::vector<double>* gradient) {
  CANOPY_REQUIRE(caches.size() == theta.size(),
                 "caches size " << caches.size() << " != theta size " << theta.size());
  if (gradient != nullptr) gradient->assign(theta.size(), 0.0);
  double cost = 0.0;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    double d = 0.0;
    cost += caches[i].Value(theta[i], gradient != nullptr ? &d : nullptr);
    if (gradient != nullptr) (*gradient)[i] = d;
  }
  return cost;
}

YawCostProblem::YawCostProblem(std::vector<Eigen::Vector3d> p_C_W, VelocityHeadings headings,
                               std::vector<double> previous_yaw,
                               std::vector<PerceptionCache> caches, const CameraFrustum& camera,
                               double mean_frustum_cells, const YawCostWeights& weights,
                               bool use_boost_overlap)
    : p_C_W_(std::move(p_C_W)),
      headings_(std::move(headings)),
      previous_yaw_(std::move(previous_yaw)),
      caches_(std::move(caches)),
      camera_(camera),
      weights_(weights),
      use_boost_overlap_(use_boost_overlap) {
  camera_.Validate();
  weights_.Validate();
  const std::size_t n = p_C_W_.size();
  CANOPY_REQUIRE(n >= 1, "p_C_W must hold at least one UAV");
  CANOPY_REQUIRE(headings_.heading.size() == n && headings_.active.size() == n,
                 "headings size " << headings_.heading.size() << " != " << n);
  CANOPY_REQUIRE(previous_yaw_.size() == n,
                 "previous_yaw size " << previous_yaw_.size() << " != " << n);
  CANOPY_REQUIRE(caches_.size() == n, "caches size " << caches_.size() << " != " << n);
  for (std::size_t i = 0; i < n; ++i) {
    CANOPY_REQUIRE(p_C_W_[i].allFinite(), "p_C_W[" << i << "] must be finite");
    CANOPY_REQUIRE(std::isfinite(previous_yaw_[i]), "previous_yaw[" << i << "] must be finite");
    CANOPY_REQUIRE(caches_[i].num_yaw_bins() >= 2, "caches[" << i << "] is empty");
  }
  CANOPY_REQUIRE(std::isfinite(mean_frustum_cells) && mean_frustum_cells > 0.0,
                 "mean_frustum_cells must be > 0, got " << mean_frustum_cells);
  overlap_scale_ =
      1.0 / (0.5 * camera_.max_depth * camera_.max_depth * std::sin(camera_.horizontal_fov));
  perception_scale_ = 1.0 / (mean_frustum_cells * std::numbers::ln2);
  view_half_width_ = std::max(0.0, 0.5 * camera_.horizontal_fov - weights_.view_margin);
  // Only read when the term is on.
  if (weights_.view_band > 0.0) {
    path_views_ = MakePathViews(p_C_W_, headings_, weights_.view_distance, camera_.max_depth);
  }
}

YawCostTerms YawCostProblem::EvaluateTerms(std::span<const double> theta) const {
  CANOPY_REQUIRE(theta.size() == p_C_W_.size(),
                 "theta size " << theta.size() << " != " << p_C_W_.size());
  YawCostTerms terms;
  terms.overlap = OverlapOfYaws(p_C_W_, theta, camera_, use_boost_overlap_);
  terms.velocity = VelocityCost(theta, headings_);
  terms.perception = PerceptionCost(theta, caches_);
  terms.smoothness = SmoothnessCost(theta, previous_yaw_);
  // l5 f_tr, normalised; with l5 = l6 = 0, J is the paper's to the bit.
  double transition = 0.0;
  if (weights_.transition_overlap > 0.0) {
    SwarmScratch<double> scratch(theta.size());
    const std::span<double> halfway = scratch.span();
    HalfwayYaws(theta, previous_yaw_, halfway);
    terms.transition = OverlapOfYaws(p_C_W_, halfway, camera_, use_boost_overlap_);
    transition = weights_.transition_overlap * overlap_scale_ * terms.transition;
  }
  // Eq. (4), Peng et al.: J = l1 f_ol + l2 f_v - l3 f_pv + l4 f_s (normalised, see weights),
  // and l5 f_tr + l6 f_vb.
  terms.view_band =
      weights_.view_band > 0.0 ? PathViewCost(theta, path_views_, view_half_width_) : 0.0;
  terms.total = transition + weights_.view_band * terms.view_band +
                weights_.overlap * overlap_scale_ * terms.overlap +
                weights_.velocity * terms.velocity -
                weights_.perception * perception_scale_ * terms.perception +
                weights_.smoothness * terms.smoothness;
  return terms;
}

double YawCostProblem::EvaluateWithGradient(std::span<const double> theta,
                                            std::vector<double>* gradient) const {
  CANOPY_REQUIRE(theta.size() == p_C_W_.size(),
                 "theta size " << theta.size() << " != " << p_C_W_.size());
  CANOPY_REQUIRE(gradient != nullptr, "gradient must not be null");
  const std::vector<FovTriangle> triangles = TrianglesOfYaws(p_C_W_, theta, camera_);
  std::vector<double> g_ol;
  std::vector<double> g_v;
  std::vector<double> g_pv;
  std::vector<double> g_s;
  const double f_ol = OverlapCostAndGradient(triangles, &g_ol);
  const double f_v = VelocityCost(theta, headings_, &g_v);
  const double f_pv = PerceptionCost(theta, caches_, &g_pv);
  const double f_s = SmoothnessCost(theta, previous_yaw_, &g_s);
  const double l1 = weights_.overlap * overlap_scale_;
  const double l3 = weights_.perception * perception_scale_;
  gradient->assign(theta.size(), 0.0);
  for (std::size_t i = 0; i < theta.size(); ++i) {
    (*gradient)[i] =
        l1 * g_ol[i] + weights_.velocity * g_v[i] - l3 * g_pv[i] + weights_.smoothness * g_s[i];
  }
  double total = l1 * f_ol + weights_.velocity * f_v - l3 * f_pv + weights_.smoothness * f_s;
  if (weights_.view_band > 0.0) {
    std::vector<double> g_vb;
    total += weights_.view_band * PathViewCost(theta, path_views_, view_half_width_, &g_vb);
    for (std::size_t i = 0; i < theta.size(); ++i) (*gradient)[i] += weights_.view_band * g_vb[i];
  }
  if (weights_.transition_overlap > 0.0) {
    std::vector<double> halfway(theta.size());
    HalfwayYaws(theta, previous_yaw_, halfway);
    std::vector<double> g_tr;
    const double l5 = weights_.transition_overlap * overlap_scale_;
    total += l5 * OverlapCostAndGradient(TrianglesOfYaws(p_C_W_, halfway, camera_), &g_tr);
    // Each halfway yaw moves at half the rate of its decision.
    for (std::size_t i = 0; i < theta.size(); ++i) (*gradient)[i] += l5 * 0.5 * g_tr[i];
  }
  return total;
}

double YawCostProblem::Evaluate(std::span<const double> theta) const {
  return EvaluateTerms(theta).total;
}

}  // namespace canopy::planner::active_sensing
