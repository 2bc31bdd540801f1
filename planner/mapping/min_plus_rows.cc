#include "planner/mapping/min_plus_rows.h"

#include <algorithm>
#include <cstring>

namespace canopy::planner::mapping {
namespace {

constexpr int kLanes = 16;  // columns of a row taken together

// Sixteen int16 lanes as a plain array; comparisons give masks of -1 (true) and 0 lanes, as
// GCC's vector comparisons do.
struct PortableLanes {
  struct V {
    std::int16_t lane[kLanes];
  };
  static V Load(const std::int16_t* p) {
    V v;
    std::memcpy(v.lane, p, sizeof(v.lane));
    return v;
  }
  static void Store(std::int16_t* p, const V& v) { std::memcpy(p, v.lane, sizeof(v.lane)); }
  static V Splat(std::int16_t x) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = x;
    return v;
  }
  static V Add(const V& a, const V& b) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = static_cast<std::int16_t>(a.lane[l] + b.lane[l]);
    return v;
  }
  static V Min(const V& a, const V& b) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = a.lane[l] < b.lane[l] ? a.lane[l] : b.lane[l];
    return v;
  }
  static V Less(const V& a, const V& b) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = a.lane[l] < b.lane[l] ? -1 : 0;
    return v;
  }
  static V Or(const V& a, const V& b) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = static_cast<std::int16_t>(a.lane[l] | b.lane[l]);
    return v;
  }
  // a where the mask lane is set, else b.
  static V Select(const V& mask, const V& a, const V& b) {
    V v;
    for (int l = 0; l < kLanes; ++l) v.lane[l] = mask.lane[l] != 0 ? a.lane[l] : b.lane[l];
    return v;
  }
  static bool Any(const V& mask) {
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any = any || mask.lane[l] != 0;
    return any;
  }
  static std::int16_t LargestLane(const V& v) {
    std::int16_t largest = v.lane[0];
    for (int l = 1; l < kLanes; ++l) largest = std::max(largest, v.lane[l]);
    return largest;
  }
};

#if CANOPY_HAVE_GNU_VECTORS
// GCC vector extension, loaded and stored unaligned. The helpers are internal and inlined, so the
// ABI of returning vectors by value (-Wpsabi's concern, which GCC reports at the end of the file)
// never applies.
#pragma GCC diagnostic ignored "-Wpsabi"
struct GnuVectorLanes {
  using V = std::int16_t __attribute__((vector_size(kLanes * sizeof(std::int16_t))));
  static V Load(const std::int16_t* p) {
    V v;
    std::memcpy(&v, p, sizeof(v));
    return v;
  }
  static void Store(std::int16_t* p, const V& v) { std::memcpy(p, &v, sizeof(v)); }
  // A broadcast by shuffle: written as V{} + x, GCC assembles the vector lane by lane here.
  static V Splat(std::int16_t x) { return __builtin_shuffle(V{x}, V{}); }
  static V Add(const V& a, const V& b) { return a + b; }
  static V Min(const V& a, const V& b) { return a < b ? a : b; }
  static V Less(const V& a, const V& b) { return a < b; }
  static V Or(const V& a, const V& b) { return a | b; }
  static V Select(const V& mask, const V& a, const V& b) { return mask ? a : b; }
  static bool Any(const V& mask) {
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any = any || mask[l] != 0;
    return any;
  }
  // The largest lane, by halving shuffles.
  static std::int16_t LargestLane(const V& lanes) {
    V v = lanes;
    v = Max(v, __builtin_shuffle(v, V{8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7}));
    v = Max(v, __builtin_shuffle(v, V{4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3}));
    v = Max(v, __builtin_shuffle(v, V{2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1}));
    v = Max(v, __builtin_shuffle(v, V{1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0}));
    return v[0];
  }

 private:
  static V Max(const V& a, const V& b) { return a > b ? a : b; }
};
#endif

// MinPlusRows on the lanes of L (PortableLanes or GnuVectorLanes). Always inlined, so that it is
// compiled for the target of each clone of its caller.
template <class L>
[[gnu::always_inline]] inline void MinPlusRowsWith(const std::int16_t* in, std::ptrdiff_t in_stride,
                                                   const std::uint8_t* in_present, int n,
                                                   std::int16_t* out, std::ptrdiff_t out_stride,
                                                   std::uint8_t* out_present, int q_begin,
                                                   int q_end, int width, std::int16_t cap2,
                                                   std::int16_t absent) {
  using V = typename L::V;
  int r = 0;
  while ((r + 1) * (r + 1) < cap2) ++r;  // the largest d with d^2 < cap2
  // Rows in [q - r, q + r] holding a value below the cap, kept as q advances.
  int near = 0;
  for (int k = std::max(0, q_begin - r); k <= std::min(n - 1, q_begin + r); ++k) {
    near += in_present[k];
  }
  for (int q = q_begin; q < q_end; ++q) {
    if (q > q_begin) {
      if (q - r - 1 >= 0) near -= in_present[q - r - 1];
      if (q + r < n) near += in_present[q + r];
    }
    std::int16_t* o = out + q * out_stride;
    if (near == 0) {
      std::fill(o, o + width, absent);
      out_present[q] = 0;
      continue;
    }
    const std::int16_t* centre = in + q * in_stride;
    bool any_below = false;
    if (width < kLanes) {  // too narrow for a chunk: column by column
      for (int x = 0; x < width; ++x) {
        std::int16_t best = centre[x];
        for (int d = 1; d * d < cap2 && d * d < best; ++d) {
          const std::int16_t dd = static_cast<std::int16_t>(d * d);
          if (q - d >= 0) best = std::min<std::int16_t>(best, centre[x - d * in_stride] + dd);
          if (q + d < n) best = std::min<std::int16_t>(best, centre[x + d * in_stride] + dd);
        }
        o[x] = best < cap2 ? best : absent;
        any_below = any_below || best < cap2;
      }
      out_present[q] = any_below ? 1 : 0;
      continue;
    }
    const V cap_v = L::Splat(cap2);
    const V absent_v = L::Splat(absent);
    V below_any = L::Splat(0);
    for (int c0 = 0; c0 < width; c0 += kLanes) {
      // The last chunk overlaps the one before it (the same values are written twice).
      const int c = std::min(c0, width - kLanes);
      V acc = L::Load(centre + c);
      std::int16_t worst = 0;
      for (int d = 1; d * d < cap2; ++d) {
        if ((d & 3) == 1) {
          worst = L::LargestLane(acc);
          if (d * d >= worst) break;
        }
        const V dd = L::Splat(static_cast<std::int16_t>(d * d));
        if (q - d >= 0 && in_present[q - d] != 0)
          acc = L::Min(acc, L::Add(L::Load(centre + c - d * in_stride), dd));
        if (q + d < n && in_present[q + d] != 0)
          acc = L::Min(acc, L::Add(L::Load(centre + c + d * in_stride), dd));
      }
      const V below = L::Less(acc, cap_v);
      L::Store(o + c, L::Select(below, acc, absent_v));
      below_any = L::Or(below_any, below);
    }
    any_below = L::Any(below_any);
    out_present[q] = any_below ? 1 : 0;
  }
}

}  // namespace

namespace detail {

void MinPlusRowsPortable(const std::int16_t* in, std::ptrdiff_t in_stride,
                         const std::uint8_t* in_present, int n, std::int16_t* out,
                         std::ptrdiff_t out_stride, std::uint8_t* out_present, int q_begin,
                         int q_end, int width, std::int16_t cap2, std::int16_t absent) {
  MinPlusRowsWith<PortableLanes>(in, in_stride, in_present, n, out, out_stride, out_present,
                                 q_begin, q_end, width, cap2, absent);
}

#if CANOPY_HAVE_GNU_VECTORS
// Compiled for AVX2 too, where the CPU has it (the same integers either way).
CANOPY_TARGET_CLONES_AVX2 void MinPlusRowsGnuVectors(
    const std::int16_t* in, std::ptrdiff_t in_stride, const std::uint8_t* in_present, int n,
    std::int16_t* out, std::ptrdiff_t out_stride, std::uint8_t* out_present, int q_begin, int q_end,
    int width, std::int16_t cap2, std::int16_t absent) {
  MinPlusRowsWith<GnuVectorLanes>(in, in_stride, in_present, n, out, out_stride, out_present,
                                  q_begin, q_end, width, cap2, absent);
}
#endif

}  // namespace detail

void MinPlusRows(const std::int16_t* in, std::ptrdiff_t in_stride, const std::uint8_t* in_present,
                 int n, std::int16_t* out, std::ptrdiff_t out_stride, std::uint8_t* out_present,
                 int q_begin, int q_end, int width, std::int16_t cap2, std::int16_t absent) {
#if CANOPY_HAVE_GNU_VECTORS
  detail::MinPlusRowsGnuVectors(in, in_stride, in_present, n, out, out_stride, out_present, q_begin,
                                q_end, width, cap2, absent);
#else
  detail::MinPlusRowsPortable(in, in_stride, in_present, n, out, out_stride, out_present, q_begin,
                              q_end, width, cap2, absent);
#endif
}

}  // namespace canopy::planner::mapping
