#include "planner/mapping/gmm.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/check.h"

namespace canopy::planner::mapping {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Points3 = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

const double kLog2Pi = std::log(2.0 * std::numbers::pi);

/// Precomputed per-component quantities: log(w) - log normaliser, mean and L^-1 (Sigma = L L^T).
struct Factor {
  double log_scale = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d l_inv = Eigen::Matrix3d::Identity();
};

/// False when the covariance is not SPD.
bool MakeFactor(const Gaussian3& g, Factor* f) {
  Eigen::LLT<Eigen::Matrix3d> llt(g.covariance);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  if (!(l.diagonal().array() > 0.0).all() || !l.allFinite()) return false;
  f->mean = g.mean;
  f->l_inv = l.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  const double log_det_half = std::log(l(0, 0)) + std::log(l(1, 1)) + std::log(l(2, 2));
  f->log_scale = (g.weight > 0.0 ? std::log(g.weight)
                                 : -std::numeric_limits<double>::infinity()) -
                 1.5 * kLog2Pi - log_det_half;
  return true;
}

std::vector<Factor> MakeFactors(const Gmm& gmm) {
  CANOPY_REQUIRE(!gmm.components.empty(), "the mixture has no components");
  std::vector<Factor> factors(gmm.components.size());
  for (std::size_t k = 0; k < factors.size(); ++k) {
    CANOPY_REQUIRE(MakeFactor(gmm.components[k], &factors[k]),
                   "component " << k << " has a covariance that is not SPD");
  }
  return factors;
}

double LogDensityWith(const std::vector<Factor>& factors, const Eigen::Vector3d& p,
                      std::vector<double>* scratch) {
  double max_term = -std::numeric_limits<double>::infinity();
  std::vector<double>& terms = *scratch;
  terms.resize(factors.size());
  for (std::size_t k = 0; k < factors.size(); ++k) {
    const Eigen::Vector3d y = factors[k].l_inv.triangularView<Eigen::Lower>() *
                              (p - factors[k].mean);
    terms[k] = factors[k].log_scale - 0.5 * y.squaredNorm();
    max_term = std::max(max_term, terms[k]);
  }
  if (!std::isfinite(max_term)) return max_term;
  double sum = 0.0;
  for (double t : terms) sum += std::exp(t - max_term);
  return max_term + std::log(sum);
}

/// E-step, Eq. (2): responsibilities (K x N, in place in `log_r`) and the mean log-likelihood.
double EStep(const Points3& x, const std::vector<Factor>& factors, RowMatrix* r,
             Eigen::ArrayXd* row_max, Eigen::ArrayXd* row_sum) {
  const Eigen::Index n = x.cols();
  const Eigen::Index num_k = static_cast<Eigen::Index>(factors.size());
  for (Eigen::Index k = 0; k < num_k; ++k) {
    const Factor& f = factors[k];
    const auto dx = x.row(0).array() - f.mean.x();
    const auto dy = x.row(1).array() - f.mean.y();
    const auto dz = x.row(2).array() - f.mean.z();
    const Eigen::Matrix3d& a = f.l_inv;
    r->row(k).array() = f.log_scale - 0.5 * ((a(0, 0) * dx).square() +
                                             (a(1, 0) * dx + a(1, 1) * dy).square() +
                                             (a(2, 0) * dx + a(2, 1) * dy + a(2, 2) * dz).square());
  }
  // Log-sum-exp over components for every point (rows are contiguous: vectorised row ops).
  *row_max = r->row(0).array().transpose();
  for (Eigen::Index k = 1; k < num_k; ++k) *row_max = row_max->max(r->row(k).array().transpose());
  row_sum->setZero(n);
  for (Eigen::Index k = 0; k < num_k; ++k) {
    r->row(k).array() = (r->row(k).array() - row_max->transpose()).exp();
    *row_sum += r->row(k).array().transpose();
  }
  const double mean_ll = (*row_max + row_sum->log()).mean();
  const Eigen::ArrayXd inv_sum = row_sum->inverse();
  for (Eigen::Index k = 0; k < num_k; ++k) r->row(k).array() *= inv_sum.transpose();
  return mean_ll;
}

}  // namespace

void EmParams::Validate() const {
  auto fail = [](const char* field, double value) {
    throw std::invalid_argument(std::string("EmParams.") + field + " is invalid: " +
                                std::to_string(value));
  };
  if (points_per_component < 1) fail("points_per_component", points_per_component);
  if (max_components < 1) fail("max_components", max_components);
  if (max_iterations < 1) fail("max_iterations", max_iterations);
  if (!(relative_tolerance >= 0.0) || !std::isfinite(relative_tolerance))
    fail("relative_tolerance", relative_tolerance);
  if (!(covariance_ridge > 0.0) || !std::isfinite(covariance_ridge))
    fail("covariance_ridge", covariance_ridge);
  if (!(min_component_mass > 0.0) || !std::isfinite(min_component_mass))
    fail("min_component_mass", min_component_mass);
}

double Gmm::LogDensity(const Eigen::Vector3d& p_W) const {
  std::vector<double> scratch;
  return LogDensityWith(MakeFactors(*this), p_W, &scratch);
}

double Gmm::MeanLogLikelihood(std::span<const Eigen::Vector3d> points_W) const {
  CANOPY_REQUIRE(!points_W.empty(), "points_W is empty");
  const std::vector<Factor> factors = MakeFactors(*this);
  std::vector<double> scratch;
  double sum = 0.0;
  for (const Eigen::Vector3d& p : points_W) sum += LogDensityWith(factors, p, &scratch);
  return sum / static_cast<double>(points_W.size());
}

int NumComponents(int num_points, const EmParams& params) {
  CANOPY_REQUIRE(num_points >= 1, "num_points must be >= 1, got " << num_points);
  params.Validate();
  const int k = (num_points + params.points_per_component - 1) / params.points_per_component;
  return std::clamp(k, 1, std::min(params.max_components, num_points));
}

EmResult FitGmm(std::span<const Eigen::Vector3d> points, const EmParams& params,
                canopy::Rng* rng) {
  params.Validate();
  CANOPY_REQUIRE(rng != nullptr, "rng is null");
  CANOPY_REQUIRE(!points.empty(), "points is empty");
  CANOPY_REQUIRE(points.size() < (std::size_t{1} << 30), "too many points: " << points.size());
  const Eigen::Index n = static_cast<Eigen::Index>(points.size());
  const int num_k = NumComponents(static_cast<int>(n), params);

  // Contiguous 3 x N storage, centred on the centroid (keeps the moment sums well conditioned).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    CANOPY_REQUIRE(points[i].allFinite(), "point " << i << " is not finite");
    centroid += points[i];
  }
  centroid /= static_cast<double>(n);
  Points3 x(3, n);
  for (Eigen::Index i = 0; i < n; ++i) x.col(i) = points[i] - centroid;

  // k-means++ seeding (Arthur & Vassilvitskii 2007).
  std::vector<Eigen::Index> centres;
  centres.reserve(num_k);
  Eigen::ArrayXd d2(n);
  centres.push_back(static_cast<Eigen::Index>(rng->UniformIndex(static_cast<std::uint64_t>(n))));
  d2 = (x.colwise() - x.col(centres.back())).colwise().squaredNorm().transpose().array();
  while (static_cast<int>(centres.size()) < num_k) {
    const double total = d2.sum();
    Eigen::Index pick = 0;
    if (!(total > 0.0)) {
      pick = static_cast<Eigen::Index>(rng->UniformIndex(static_cast<std::uint64_t>(n)));
    } else {
      const double u = rng->Uniform() * total;
      double acc = 0.0;
      pick = n - 1;
      for (Eigen::Index i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc > u) {
          pick = i;
          break;
        }
      }
    }
    centres.push_back(pick);
    d2 = d2.min((x.colwise() - x.col(pick)).colwise().squaredNorm().transpose().array());
  }

  // Hard assignment to the nearest centre gives the initial weights, means and covariances.
  const Eigen::Vector3d global_var =
      (x.array().square().rowwise().sum() / static_cast<double>(n)).matrix();
  std::vector<Gaussian3> comp(num_k);
  {
    std::vector<int> label(n, 0);
    Eigen::ArrayXd best = Eigen::ArrayXd::Constant(n, std::numeric_limits<double>::infinity());
    for (int k = 0; k < num_k; ++k) {
      const Eigen::ArrayXd dk =
          (x.colwise() - x.col(centres[k])).colwise().squaredNorm().transpose().array();
      for (Eigen::Index i = 0; i < n; ++i) {
        if (dk[i] < best[i]) {
          best[i] = dk[i];
          label[i] = k;
        }
      }
    }
    std::vector<double> count(num_k, 0.0);
    std::vector<Eigen::Vector3d> sum(num_k, Eigen::Vector3d::Zero());
    std::vector<Eigen::Matrix3d> scatter(num_k, Eigen::Matrix3d::Zero());
    for (Eigen::Index i = 0; i < n; ++i) {
      count[label[i]] += 1.0;
      sum[label[i]] += x.col(i);
    }
    for (int k = 0; k < num_k; ++k) comp[k].mean = sum[k] / std::max(count[k], 1.0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d d = x.col(i) - comp[label[i]].mean;
      scatter[label[i]] += d * d.transpose();
    }
    const double small_var = global_var.mean() / std::pow(static_cast<double>(num_k), 2.0 / 3.0);
    for (int k = 0; k < num_k; ++k) {
      comp[k].weight = count[k] / static_cast<double>(n);
      if (count[k] >= 4.0) {
        comp[k].covariance = scatter[k] / count[k];
      } else {
        comp[k].covariance = Eigen::Matrix3d::Identity() * small_var;
      }
      comp[k].covariance.diagonal().array() += params.covariance_ridge;
    }
  }

  std::vector<Factor> factors(num_k);
  auto refactor = [&](const std::vector<Gaussian3>& previous) {
    for (int k = 0; k < num_k; ++k) {
      if (!MakeFactor(comp[k], &factors[k])) {
        // Rounding made it indefinite: keep the previous shape (always SPD).
        comp[k].mean = previous[k].mean;
        comp[k].covariance = previous[k].covariance;
        CANOPY_CHECK(MakeFactor(comp[k], &factors[k]));
      }
    }
  };
  refactor(comp);

  RowMatrix r(num_k, n);
  Eigen::ArrayXd row_max(n);
  Eigen::ArrayXd row_sum(n);
  EmResult result;
  result.mean_log_likelihood.push_back(EStep(x, factors, &r, &row_max, &row_sum));
  const double n_d = static_cast<double>(n);
  for (int iter = 1; iter <= params.max_iterations; ++iter) {
    // M-step, Eq. (3): weights, means and covariances from the responsibilities.
    const std::vector<Gaussian3> previous = comp;
    for (int k = 0; k < num_k; ++k) {
      const auto rk = r.row(k).array();
      const double mass = rk.sum();
      comp[k].weight = mass / n_d;
      if (mass < params.min_component_mass) continue;
      const auto x0 = x.row(0).array();
      const auto x1 = x.row(1).array();
      const auto x2 = x.row(2).array();
      const Eigen::Array<double, 1, Eigen::Dynamic> r0 = rk * x0;
      const Eigen::Array<double, 1, Eigen::Dynamic> r1 = rk * x1;
      const Eigen::Vector3d mean(r0.sum() / mass, r1.sum() / mass, (rk * x2).sum() / mass);
      Eigen::Matrix3d s;
      s(0, 0) = (r0 * x0).sum();
      s(0, 1) = (r0 * x1).sum();
      s(0, 2) = (r0 * x2).sum();
      s(1, 1) = (r1 * x1).sum();
      s(1, 2) = (r1 * x2).sum();
      s(2, 2) = (rk * x2 * x2).sum();
      s(1, 0) = s(0, 1);
      s(2, 0) = s(0, 2);
      s(2, 1) = s(1, 2);
      comp[k].mean = mean;
      comp[k].covariance = s / mass - mean * mean.transpose();
      comp[k].covariance.diagonal().array() += params.covariance_ridge;
    }
    refactor(previous);
    const double ll = EStep(x, factors, &r, &row_max, &row_sum);
    const double prev_ll = result.mean_log_likelihood.back();
    result.mean_log_likelihood.push_back(ll);
    result.iterations = iter;
    if (std::abs(ll - prev_ll) <= params.relative_tolerance * std::abs(ll)) {
      result.converged = true;
      break;
    }
  }
  result.gmm.components = comp;
  for (Gaussian3& g : result.gmm.components) g.mean += centroid;
  return result;
}

}  // namespace canopy::planner::mapping
