#include "planner/mapping/gmm_log_terms.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "common/portability.h"
#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

// A mixture's factors and a cloud of points, at several scales.
struct TermsInput {
  std::vector<LogTermFactor> factors;
  std::vector<double> x0, x1, x2;
};

TermsInput RandomInput(Rng* rng) {
  TermsInput in;
  const int num_k = 1 + static_cast<int>(rng->UniformIndex(16));
  // Point counts below, at and above the vector widths, odd and even.
  const int n = 1 + static_cast<int>(rng->UniformIndex(300));
  const double scale = std::pow(10.0, rng->Uniform(-3.0, 3.0));
  for (int k = 0; k < num_k; ++k) {
    LogTermFactor f;
    f.log_scale = rng->Uniform(-20.0, 5.0);
    f.mean = scale * Eigen::Vector3d(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        // Lower triangle: L^-1 of some covariance; the upper one must not be read.
        f.l_inv(r, c) = r == c  ? rng->Uniform(0.1, 10.0) / scale
                        : r > c ? rng->Uniform(-5.0, 5.0) / scale
                                : std::numeric_limits<double>::quiet_NaN();
      }
    }
    in.factors.push_back(f);
  }
  for (int i = 0; i < n; ++i) {
    in.x0.push_back(scale * rng->Uniform(-2.0, 2.0));
    in.x1.push_back(scale * rng->Uniform(-2.0, 2.0));
    in.x2.push_back(scale * rng->Uniform(-2.0, 2.0));
  }
  return in;
}

using Terms = void (*)(const double*, const double*, const double*, std::ptrdiff_t,
                       std::span<const LogTermFactor>, double*);

std::vector<double> Evaluate(Terms terms, const TermsInput& in) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(in.x0.size());
  std::vector<double> out(in.factors.size() * in.x0.size(),
                          std::numeric_limits<double>::quiet_NaN());
  terms(in.x0.data(), in.x1.data(), in.x2.data(), n, in.factors, out.data());
  return out;
}

// Bit for bit: NaN (never expected) would differ too.
void ExpectSameBits(const std::vector<double>& a, const std::vector<double>& b, int case_index) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i], b[i]) << "case " << case_index << ", term " << i;
  }
}

constexpr int kNumCases = 500;

TEST(GmmLogTermsTest, PortablePathEqualsTheDensity) {
  Rng rng(21);
  for (int c = 0; c < kNumCases; ++c) {
    const TermsInput in = RandomInput(&rng);
    const std::vector<double> out = Evaluate(detail::LogTermsPortable, in);
    const std::size_t n = in.x0.size();
    for (std::size_t k = 0; k < in.factors.size(); ++k) {
      const LogTermFactor& f = in.factors[k];
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d y = f.l_inv.triangularView<Eigen::Lower>() *
                                  (Eigen::Vector3d(in.x0[i], in.x1[i], in.x2[i]) - f.mean);
        const double expected = f.log_scale - 0.5 * y.squaredNorm();
        ASSERT_NEAR(out[k * n + i], expected, 1e-12 * (1.0 + y.squaredNorm()))
            << "case " << c << ", component " << k << ", point " << i;
      }
    }
  }
}

TEST(GmmLogTermsTest, ClonedPathEqualsPortablePath) {
#if CANOPY_HAVE_X86_TARGET_CLONES
  Rng rng(22);
  for (int c = 0; c < kNumCases; ++c) {
    const TermsInput in = RandomInput(&rng);
    ExpectSameBits(Evaluate(detail::LogTermsCloned, in), Evaluate(detail::LogTermsPortable, in), c);
  }
#else
  GTEST_SKIP() << "no target_clones on this target: LogTerms is the portable path";
#endif
}

TEST(GmmLogTermsTest, SelectedPathEqualsPortablePath) {
  Rng rng(23);
  for (int c = 0; c < kNumCases; ++c) {
    const TermsInput in = RandomInput(&rng);
    ExpectSameBits(Evaluate(LogTerms, in), Evaluate(detail::LogTermsPortable, in), c);
  }
}

}  // namespace
}  // namespace canopy::planner::mapping
