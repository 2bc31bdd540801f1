#pragma once

#include <cstddef>
#include <cstdint>

#include "common/portability.h"

namespace canopy::planner::mapping {

/// The windowed pass of a capped squared distance transform, over rows of `width` columns (the
/// ESDF's y and z passes, see Esdf): out row q = min over d of (in row q + d) + d^2, for q in
/// [q_begin, q_end), elementwise; values at or above cap2 come out as `absent`. Rows are `n`
/// long in the pass direction, `in_stride` / `out_stride` apart. Only |d| with d^2 < cap2 can
/// bring a value below the cap, and once d^2 reaches the largest value held by every column of
/// a chunk of columns no further row can lower it: the loop stops there (the largest value is
/// taken every 4 offsets; a stale one is larger, so the loop only runs longer).
/// `in_present[q]`: row q of `in` holds a value below the cap (a row without one must be all
/// `absent`, and is skipped); `out_present[q]` is written likewise for out row q. Integer
/// arithmetic, exact as long as absent + cap2 stays below 2^15: the result equals the lower
/// envelope's (Esdf::Transform1d) exactly, and is the same on every path below.
void MinPlusRows(const std::int16_t* in, std::ptrdiff_t in_stride, const std::uint8_t* in_present,
                 int n, std::int16_t* out, std::ptrdiff_t out_stride, std::uint8_t* out_present,
                 int q_begin, int q_end, int width, std::int16_t cap2, std::int16_t absent);

namespace detail {

/// MinPlusRows on plain arrays of 16 lanes (the compiler may vectorise them): the path where
/// GCC vectors are not available, and the reference of the test of the vector path.
void MinPlusRowsPortable(const std::int16_t* in, std::ptrdiff_t in_stride,
                         const std::uint8_t* in_present, int n, std::int16_t* out,
                         std::ptrdiff_t out_stride, std::uint8_t* out_present, int q_begin,
                         int q_end, int width, std::int16_t cap2, std::int16_t absent);

#if CANOPY_HAVE_GNU_VECTORS
/// MinPlusRows on GCC vectors of 16 int16 lanes (one AVX2 register where the CPU has it, else
/// two SSE2 ones): what MinPlusRows runs on x86-64.
void MinPlusRowsGnuVectors(const std::int16_t* in, std::ptrdiff_t in_stride,
                           const std::uint8_t* in_present, int n, std::int16_t* out,
                           std::ptrdiff_t out_stride, std::uint8_t* out_present, int q_begin,
                           int q_end, int width, std::int16_t cap2, std::int16_t absent);
#endif

}  // namespace detail
}  // namespace canopy::planner::mapping
