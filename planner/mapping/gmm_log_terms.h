#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>

#include "common/portability.h"

namespace canopy::planner::mapping {

/// One mixture component's precomputed terms: log w_k N(x | mu_k, Sigma_k) =
/// log_scale - |l_inv (x - mean)|^2 / 2, with Sigma_k = L L^T and l_inv = L^-1 (lower
/// triangular; the upper triangle is not read).
struct LogTermFactor {
  double log_scale = 0.0;  ///< log(w) - log of the normaliser.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d l_inv = Eigen::Matrix3d::Identity();
};

/// log w_k N(x_i | mu_k, Sigma_k) for every component k and point i into out[k * n + i]: the
/// points' coordinates are x0[i], x1[i], x2[i], i in [0, n). Contiguous rows, vectorised by the
/// compiler. The same values on every path below.
void LogTerms(const double* x0, const double* x1, const double* x2, std::ptrdiff_t n,
              std::span<const LogTermFactor> factors, double* out);

namespace detail {

/// LogTerms compiled once for the baseline target: the path where target_clones is not
/// available, and the reference of the test of the cloned path.
void LogTermsPortable(const double* x0, const double* x1, const double* x2, std::ptrdiff_t n,
                      std::span<const LogTermFactor> factors, double* out);

#if CANOPY_HAVE_X86_TARGET_CLONES
/// LogTerms compiled for AVX2 and for the baseline x86-64 (CANOPY_TARGET_CLONES_AVX2), the CPU
/// picking: what LogTerms runs on x86-64.
void LogTermsCloned(const double* x0, const double* x1, const double* x2, std::ptrdiff_t n,
                    std::span<const LogTermFactor> factors, double* out);
#endif

}  // namespace detail
}  // namespace canopy::planner::mapping
