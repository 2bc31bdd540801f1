#include "planner/mapping/gmm_log_terms.h"

namespace canopy::planner::mapping {
namespace {

// The loop of LogTerms. Always inlined, so that it is compiled for the target of each clone of
// its caller.
[[gnu::always_inline]] inline void LogTermsLoop(const double* x0, const double* x1,
                                                const double* x2, std::ptrdiff_t n,
                                                std::span<const LogTermFactor> factors,
                                                double* out) {
  const std::size_t num_k = factors.size();
  for (std::size_t k = 0; k < num_k; ++k) {
    const LogTermFactor& f = factors[k];
    const double m0 = f.mean.x(), m1 = f.mean.y(), m2 = f.mean.z();
    const double a00 = f.l_inv(0, 0), a10 = f.l_inv(1, 0), a11 = f.l_inv(1, 1);
    const double a20 = f.l_inv(2, 0), a21 = f.l_inv(2, 1), a22 = f.l_inv(2, 2);
    const double c = f.log_scale;
    double* row = out + static_cast<std::ptrdiff_t>(k) * n;
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const double dx = x0[i] - m0;
      const double dy = x1[i] - m1;
      const double dz = x2[i] - m2;
      const double y0 = a00 * dx;
      const double y1 = a10 * dx + a11 * dy;
      const double y2 = a20 * dx + a21 * dy + a22 * dz;
      row[i] = c - 0.5 * (y0 * y0 + y1 * y1 + y2 * y2);
    }
  }
}

}  // namespace

namespace detail {

void LogTermsPortable(const double* x0, const double* x1, const double* x2, std::ptrdiff_t n,
                      std::span<const LogTermFactor> factors, double* out) {
  LogTermsLoop(x0, x1, x2, n, factors, out);
}

#if CANOPY_HAVE_X86_TARGET_CLONES
CANOPY_TARGET_CLONES_AVX2 void LogTermsCloned(const double* x0, const double* x1, const double* x2,
                                              std::ptrdiff_t n,
                                              std::span<const LogTermFactor> factors, double* out) {
  LogTermsLoop(x0, x1, x2, n, factors, out);
}
#endif

}  // namespace detail

void LogTerms(const double* x0, const double* x1, const double* x2, std::ptrdiff_t n,
              std::span<const LogTermFactor> factors, double* out) {
#if CANOPY_HAVE_X86_TARGET_CLONES
  detail::LogTermsCloned(x0, x1, x2, n, factors, out);
#else
  detail::LogTermsPortable(x0, x1, x2, n, factors, out);
#endif
}

}  // namespace canopy::planner::mapping
