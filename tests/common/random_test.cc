#include "common/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace canopy {
namespace {

TEST(RngTest, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.Uniform();
    EXPECT_EQ(x, b.Uniform());
    differs |= (x != c.Uniform());
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, UniformMomentsMatch) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sum2 / n - 0.25, 1.0 / 12.0, 0.002);
}

TEST(RngTest, NormalMomentsMatch) {
  Rng rng(9);
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal(1.0, 2.0);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(sum2 / n - mean * mean, 4.0, 0.05);
}

TEST(RngTest, UniformIndexIsUnbiasedAndInRange) {
  Rng rng(3);
  std::vector<int> counts(7, 0);
  const int n = 70000;
  for (int i = 0; i < n; ++i) {
    const auto k = rng.UniformIndex(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, n / 7.0, 5.0 * std::sqrt(n / 7.0));
}

TEST(RngTest, StreamsAreIndependentOfDraws) {
  Rng s1 = Rng::ForStream(5, 1);
  Rng s1b = Rng::ForStream(5, 1);
  Rng s2 = Rng::ForStream(5, 2);
  EXPECT_EQ(s1.NextU64(), s1b.NextU64());
  EXPECT_NE(Rng::ForStream(5, 1).NextU64(), s2.NextU64());
}

}  // namespace
}  // namespace canopy
