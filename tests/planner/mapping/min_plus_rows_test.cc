#include "planner/mapping/min_plus_rows.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "common/portability.h"
#include "common/random.h"

namespace canopy::planner::mapping {
namespace {

// The ESDF's absent value and its largest windowed cap (Esdf::kAbsent16, kMaxWindowedRadius^2).
constexpr std::int16_t kAbsent = 1 << 14;
constexpr int kMaxCap2 = 40 * 40;
// Written where the pass must not write: rows outside [q_begin, q_end) and the padding.
constexpr std::int16_t kUntouched = -7;
constexpr std::uint8_t kUntouchedFlag = 0xA5;

// One pass's input: n rows of `width` columns, `in_stride` apart (the padding holds 0, lower
// than any value, so that a read of it would show in the result).
struct PassInput {
  int n = 0;
  int width = 0;
  std::ptrdiff_t in_stride = 0;
  std::ptrdiff_t out_stride = 0;
  int q_begin = 0;
  int q_end = 0;
  std::int16_t cap2 = 0;
  std::vector<std::int16_t> in;
  std::vector<std::uint8_t> in_present;
};

struct PassOutput {
  std::vector<std::int16_t> out;
  std::vector<std::uint8_t> out_present;
  bool operator==(const PassOutput&) const = default;
};

PassInput RandomInput(Rng* rng) {
  PassInput c;
  c.n = 1 + static_cast<int>(rng->UniformIndex(60));
  // Narrower than the 16 lanes, and wider, by a multiple of them or not.
  c.width = 1 + static_cast<int>(rng->UniformIndex(70));
  c.in_stride = c.width + static_cast<std::ptrdiff_t>(rng->UniformIndex(4));
  c.out_stride = c.width + static_cast<std::ptrdiff_t>(rng->UniformIndex(4));
  c.q_begin = static_cast<int>(rng->UniformIndex(c.n));
  c.q_end = c.q_begin + 1 + static_cast<int>(rng->UniformIndex(c.n - c.q_begin));
  const int caps[] = {1, 2, 4, 5, 400, kMaxCap2};
  c.cap2 = static_cast<std::int16_t>(rng->Uniform() < 0.3 ? caps[rng->UniformIndex(6)]
                                                          : 1 + rng->UniformIndex(kMaxCap2));
  const double absent_fraction = rng->Uniform();
  const double empty_row_fraction = 0.6 * rng->Uniform();
  c.in.assign(static_cast<std::size_t>(c.n * c.in_stride), 0);
  c.in_present.assign(static_cast<std::size_t>(c.n), 0);
  for (int q = 0; q < c.n; ++q) {
    const bool empty = rng->Uniform() < empty_row_fraction;  // all absent, marked so
    // A row marked present may still hold only absent values.
    c.in_present[q] = empty ? 0 : 1;
    for (int x = 0; x < c.width; ++x) {
      c.in[q * c.in_stride + x] =
          empty || rng->Uniform() < absent_fraction
              ? kAbsent
              : static_cast<std::int16_t>(rng->UniformIndex(static_cast<std::uint64_t>(c.cap2)));
    }
  }
  return c;
}

PassOutput Untouched(const PassInput& c) {
  PassOutput o;
  o.out.assign(static_cast<std::size_t>(c.n * c.out_stride), kUntouched);
  o.out_present.assign(static_cast<std::size_t>(c.n), kUntouchedFlag);
  return o;
}

// The pass by its definition: the minimum over every row p of in(p) + (q - p)^2.
PassOutput BruteForce(const PassInput& c) {
  PassOutput o = Untouched(c);
  for (int q = c.q_begin; q < c.q_end; ++q) {
    bool any_below = false;
    for (int x = 0; x < c.width; ++x) {
      int best = kAbsent;
      for (int p = 0; p < c.n; ++p) {
        best = std::min(best, c.in[p * c.in_stride + x] + (q - p) * (q - p));
      }
      o.out[q * c.out_stride + x] = best < c.cap2 ? static_cast<std::int16_t>(best) : kAbsent;
      any_below = any_below || best < c.cap2;
    }
    o.out_present[q] = any_below ? 1 : 0;
  }
  return o;
}

using Pass = void (*)(const std::int16_t*, std::ptrdiff_t, const std::uint8_t*, int, std::int16_t*,
                      std::ptrdiff_t, std::uint8_t*, int, int, int, std::int16_t, std::int16_t);

PassOutput RunPass(Pass pass, const PassInput& c) {
  PassOutput o = Untouched(c);
  pass(c.in.data(), c.in_stride, c.in_present.data(), c.n, o.out.data(), c.out_stride,
       o.out_present.data(), c.q_begin, c.q_end, c.width, c.cap2, kAbsent);
  return o;
}

constexpr int kNumCases = 1500;

TEST(MinPlusRowsTest, PortablePathEqualsTheDefinition) {
  Rng rng(11);
  for (int i = 0; i < kNumCases; ++i) {
    const PassInput c = RandomInput(&rng);
    ASSERT_EQ(RunPass(detail::MinPlusRowsPortable, c), BruteForce(c))
        << "case " << i << ": n " << c.n << ", width " << c.width << ", cap2 " << c.cap2;
  }
}

TEST(MinPlusRowsTest, GnuVectorPathEqualsPortablePath) {
#if CANOPY_HAVE_GNU_VECTORS
  Rng rng(12);
  for (int i = 0; i < kNumCases; ++i) {
    const PassInput c = RandomInput(&rng);
    ASSERT_EQ(RunPass(detail::MinPlusRowsGnuVectors, c), RunPass(detail::MinPlusRowsPortable, c))
        << "case " << i << ": n " << c.n << ", width " << c.width << ", cap2 " << c.cap2;
  }
#else
  GTEST_SKIP() << "no GCC vectors on this target: MinPlusRows is the portable path";
#endif
}

TEST(MinPlusRowsTest, SelectedPathEqualsPortablePath) {
  Rng rng(13);
  for (int i = 0; i < kNumCases; ++i) {
    const PassInput c = RandomInput(&rng);
    ASSERT_EQ(RunPass(MinPlusRows, c), RunPass(detail::MinPlusRowsPortable, c)) << "case " << i;
  }
}

}  // namespace
}  // namespace canopy::planner::mapping
