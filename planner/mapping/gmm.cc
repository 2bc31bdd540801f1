#include "planner/mapping/gmm.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/check.h"
#include "planner/mapping/gmm_log_terms.h"

namespace canopy::planner::mapping {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Points3 = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

const double kLog2Pi = std::log(2.0 * std::numbers::pi);

/// Precomputed per-component quantities: log(w) - log normaliser, mean and L^-1 (Sigma = L L^T).
using Factor = LogTermFactor;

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

/// Responsibility-weighted sums of one component: the sufficient statistics of the M-step.
struct Stats {
  double mass = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  ///< Upper triangle filled.
};

/// Terms exp(t - max) below exp(kCut) ~ 4e-18 are dropped: far under double precision of the
/// per-point sum, and most point-component pairs of a surface cloud fall there.
constexpr double kCut = -40.0;

/// E-step, Eq. (2), fused with the M-step's sums: responsibilities of every point by
/// log-sum-exp over components, accumulated into `stats`. Returns the mean log-likelihood.
/// `log_terms` (K x N, row-major) is scratch.
double EStep(const Points3& x, const std::vector<Factor>& factors, RowMatrix* log_terms,
             std::vector<Stats>* stats) {
  const Eigen::Index n = x.cols();
  const int num_k = static_cast<int>(factors.size());
  const double* x0 = x.row(0).data();
  const double* x1 = x.row(1).data();
  const double* x2 = x.row(2).data();
  LogTerms(x0, x1, x2, n, factors, log_terms->data());
  for (Stats& st : *stats) st = Stats();
  const double* terms = log_terms->data();
  double ll_sum = 0.0;
  // log of the per-point sums, taken once per 32 points (each sum lies in [1, K]).
  double sum_product = 1.0;
  int in_product = 0;
  double resp[64];
  int active[64];
  std::vector<double> big_resp;
  std::vector<int> big_active;
  double* r = resp;
  int* act = active;
  if (num_k > 64) {
    big_resp.resize(num_k);
    big_active.resize(num_k);
    r = big_resp.data();
    act = big_active.data();
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double max_term = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < num_k; ++k) max_term = std::max(max_term, terms[k * n + i]);
    int num_active = 0;
    double sum = 0.0;
    for (int k = 0; k < num_k; ++k) {
      const double d = terms[k * n + i] - max_term;
      if (d > kCut) {
        const double e = d == 0.0 ? 1.0 : std::exp(d);  // exp(0) = 1 exactly: no call for the max
        r[num_active] = e;
        act[num_active++] = k;
        sum += e;
      }
    }
    ll_sum += max_term;
    sum_product *= sum;
    if (++in_product == 32 || sum_product > 1e200) {
      ll_sum += std::log(sum_product);
      sum_product = 1.0;
      in_product = 0;
    }
    const double inv = 1.0 / sum;
    const double px = x0[i], py = x1[i], pz = x2[i];
    for (int j = 0; j < num_active; ++j) {
      const double w = r[j] * inv;
      Stats& st = (*stats)[act[j]];
      st.mass += w;
      const double wx = w * px, wy = w * py, wz = w * pz;
      st.first += Eigen::Vector3d(wx, wy, wz);
      st.second(0, 0) += wx * px;
      st.second(0, 1) += wx * py;
      st.second(0, 2) += wx * pz;
      st.second(1, 1) += wy * py;
      st.second(1, 2) += wy * pz;
      st.second(2, 2) += wz * pz;
    }
  }
  ll_sum += std::log(sum_product);
  return ll_sum / static_cast<double>(n);
}

/// FitGmm takes fewer points than this (their indices and counts stay far inside int).
constexpr std::size_t kMaxPoints = std::size_t{1} << 30;
/// A cluster of fewer points than this starts EM with a round covariance instead of its own
/// scatter (which would be singular or nearly so).
constexpr double kMinClusterPointsForScatter = 4.0;

/// The points as contiguous 3 x N storage, centred on their centroid (keeps the moment sums
/// well conditioned).
struct CentredPoints {
  Points3 x;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

CentredPoints CentrePoints(std::span<const Eigen::Vector3d> points) {
  const Eigen::Index n = static_cast<Eigen::Index>(points.size());
  CentredPoints centred;
  for (Eigen::Index i = 0; i < n; ++i) {
    CANOPY_REQUIRE(points[i].allFinite(), "point " << i << " is not finite");
    centred.centroid += points[i];
  }
  centred.centroid /= static_cast<double>(n);
  centred.x.resize(3, n);
  for (Eigen::Index i = 0; i < n; ++i) centred.x.col(i) = points[i] - centred.centroid;
  return centred;
}

/// k-means++ seeding (Arthur & Vassilvitskii 2007): the indices of num_k points of x, each
/// drawn with probability proportional to its squared distance to the nearest one drawn before.
std::vector<Eigen::Index> SeedCentres(const Points3& x, int num_k, canopy::Rng* rng) {
  const Eigen::Index n = x.cols();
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
  return centres;
}

/// A k-means partition of the points: centres, each point's cluster and each cluster's size.
struct Clusters {
  Eigen::Matrix3Xd centre;
  Eigen::ArrayXi label;
  std::vector<double> count;
};

/// Lloyd (k-means) from the seed points: the points labelled by their nearest seed, then
/// `iterations` times the centres moved to their clusters' means and the points labelled again.
Clusters LloydClusters(const Points3& x, const std::vector<Eigen::Index>& seeds, int iterations) {
  const Eigen::Index n = x.cols();
  const int num_k = static_cast<int>(seeds.size());
  Clusters clusters;
  clusters.centre.resize(3, num_k);
  for (int k = 0; k < num_k; ++k) clusters.centre.col(k) = x.col(seeds[k]);
  clusters.label = Eigen::ArrayXi::Zero(n);
  clusters.count.assign(num_k, 0.0);
  Eigen::ArrayXd best(n);
  Eigen::ArrayXd dk(n);
  for (int lloyd = 0; lloyd <= iterations; ++lloyd) {
    best.setConstant(std::numeric_limits<double>::infinity());
    for (int k = 0; k < num_k; ++k) {
      dk = (x.row(0).array() - clusters.centre(0, k)).square().transpose() +
           (x.row(1).array() - clusters.centre(1, k)).square().transpose() +
           (x.row(2).array() - clusters.centre(2, k)).square().transpose();
      clusters.label = (dk < best).select(k, clusters.label);
      best = best.min(dk);
    }
    std::vector<Eigen::Vector3d> sum(num_k, Eigen::Vector3d::Zero());
    std::fill(clusters.count.begin(), clusters.count.end(), 0.0);
    for (Eigen::Index i = 0; i < n; ++i) {
      clusters.count[clusters.label[i]] += 1.0;
      sum[clusters.label[i]] += x.col(i);
    }
    for (int k = 0; k < num_k; ++k) {
      if (clusters.count[k] > 0.0) clusters.centre.col(k) = sum[k] / clusters.count[k];
    }
  }
  return clusters;
}

/// The components EM starts from: each cluster's share of the points, centre and scatter
/// (+ `ridge` on the diagonal, m^2). Far cheaper than EM iterations, and EM then needs fewer.
std::vector<Gaussian3> ClusterComponents(const Points3& x, const Clusters& clusters, double ridge) {
  const Eigen::Index n = x.cols();
  const int num_k = static_cast<int>(clusters.count.size());
  std::vector<Eigen::Matrix3d> scatter(num_k, Eigen::Matrix3d::Zero());
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d d = x.col(i) - clusters.centre.col(clusters.label[i]);
    scatter[clusters.label[i]] += d * d.transpose();
  }
  // A small cluster's covariance: the cloud's variance shrunk as for one of num_k equal cubes
  // (edge, and so standard deviation, in proportion to num_k^(-1/3)).
  const Eigen::Vector3d global_var =
      (x.array().square().rowwise().sum() / static_cast<double>(n)).matrix();
  const double small_var = global_var.mean() / std::pow(static_cast<double>(num_k), 2.0 / 3.0);
  std::vector<Gaussian3> comp(num_k);
  for (int k = 0; k < num_k; ++k) {
    comp[k].mean = clusters.centre.col(k);
    comp[k].weight = clusters.count[k] / static_cast<double>(n);
    if (clusters.count[k] >= kMinClusterPointsForScatter) {
      comp[k].covariance = scatter[k] / clusters.count[k];
    } else {
      comp[k].covariance = Eigen::Matrix3d::Identity() * small_var;
    }
    comp[k].covariance.diagonal().array() += ridge;
  }
  return comp;
}

/// M-step, Eq. (3): weights, means and covariances (+ ridge) from the responsibility sums of
/// n_points points; a component with less mass than min_component_mass keeps its previous mean
/// and covariance.
std::vector<Gaussian3> MStep(const std::vector<Stats>& stats,
                             const std::vector<Gaussian3>& previous, double n_points,
                             const EmParams& params) {
  std::vector<Gaussian3> comp = previous;
  for (std::size_t k = 0; k < comp.size(); ++k) {
    const Stats& st = stats[k];
    comp[k].weight = st.mass / n_points;
    if (st.mass < params.min_component_mass) continue;
    const Eigen::Vector3d mean = st.first / st.mass;
    Eigen::Matrix3d cov = st.second / st.mass;
    cov(1, 0) = cov(0, 1);
    cov(2, 0) = cov(0, 2);
    cov(2, 1) = cov(1, 2);
    cov -= mean * mean.transpose();
    cov.diagonal().array() += params.covariance_ridge;
    comp[k].mean = mean;
    comp[k].covariance = cov;
  }
  return comp;
}

/// The factors of `comp`; a component that rounding made indefinite gets back its previous
/// mean and covariance (always SPD) first. `previous` may be `*comp` itself.
void Refactor(const std::vector<Gaussian3>& previous, std::vector<Gaussian3>* comp,
              std::vector<Factor>* factors) {
  for (std::size_t k = 0; k < comp->size(); ++k) {
    Gaussian3& g = (*comp)[k];
    if (!MakeFactor(g, &(*factors)[k])) {
      g.mean = previous[k].mean;
      g.covariance = previous[k].covariance;
      CANOPY_CHECK(MakeFactor(g, &(*factors)[k]));
    }
  }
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
  if (kmeans_iterations < 0) fail("kmeans_iterations", kmeans_iterations);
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
  CANOPY_REQUIRE(points.size() < kMaxPoints, "too many points: " << points.size());
  const Eigen::Index n = static_cast<Eigen::Index>(points.size());
  const int num_k = NumComponents(static_cast<int>(n), params);
  const CentredPoints centred = CentrePoints(points);
  const Points3& x = centred.x;
  std::vector<Gaussian3> comp =
      ClusterComponents(x, LloydClusters(x, SeedCentres(x, num_k, rng), params.kmeans_iterations),
                        params.covariance_ridge);
  std::vector<Factor> factors(num_k);
  Refactor(comp, &comp, &factors);

  RowMatrix log_terms(num_k, n);
  std::vector<Stats> stats(num_k);
  EmResult result;
  result.mean_log_likelihood.push_back(EStep(x, factors, &log_terms, &stats));
  for (int iter = 1; iter <= params.max_iterations; ++iter) {
    std::vector<Gaussian3> next = MStep(stats, comp, static_cast<double>(n), params);
    Refactor(comp, &next, &factors);
    comp = std::move(next);
    const double ll = EStep(x, factors, &log_terms, &stats);
    const double prev_ll = result.mean_log_likelihood.back();
    result.mean_log_likelihood.push_back(ll);
    result.iterations = iter;
    if (std::abs(ll - prev_ll) <= params.relative_tolerance * std::abs(ll)) {
      result.converged = true;
      break;
    }
  }
  result.gmm.components = std::move(comp);
  for (Gaussian3& g : result.gmm.components) g.mean += centred.centroid;
  return result;
}

}  // namespace canopy::planner::mapping
