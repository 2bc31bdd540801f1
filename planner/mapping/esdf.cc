#include "planner/mapping/esdf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "common/check.h"
#include "planner/mapping/min_plus_rows.h"

namespace canopy::planner::mapping {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int FloorMod(int a, int n) {
  const int m = a % n;
  return m < 0 ? m + n : m;
}

}  // namespace

void EsdfParams::Validate() const {
  if (!(max_distance > 0.0) || !std::isfinite(max_distance)) {
    throw std::invalid_argument("EsdfParams.max_distance is invalid: " +
                                std::to_string(max_distance));
  }
}

Esdf::Esdf(const EsdfParams& params, const OccupancyGrid& grid) : params_(params) {
  params_.Validate();
  const std::span<const float> log_odds = grid.log_odds_storage();
  const float threshold = grid.occupied_threshold();
  UpdateWhole(grid, std::none_of(log_odds.begin(), log_odds.end(),
                                 [threshold](float l) { return l > threshold; }));
}

double Esdf::CappedDistance() const {
  return std::min(std::sqrt(cap2_) * resolution_, params_.max_distance);
}

void Esdf::TakeGeometry(const OccupancyGrid& grid) {
  resolution_ = grid.resolution();
  size_ = grid.size_cells();
  origin_ = grid.window_origin();
  for (int i = 0; i < 3; ++i) base_[i] = FloorMod(origin_[i], size_[i]);
  grid_version_ = grid.window_version();
  const double cells = params_.max_distance / resolution_;
  cap2_ = cells * cells;
  // The distance of every squared cell distance below the cap, when that is a small table.
  distance_of_.clear();
  if (cap2_ <= 1 << 16) {
    distance_of_.resize(static_cast<std::size_t>(std::ceil(cap2_)));
    for (std::size_t v = 0; v < distance_of_.size(); ++v) {
      distance_of_[v] =
          std::min(std::sqrt(static_cast<double>(v)) * resolution_, params_.max_distance);
    }
  }
  // UpdateAll's Compute writes every cell.
  distance_.resize(static_cast<std::size_t>(size_.prod()));
  const int longest = size_.maxCoeff();
  row_.resize(longest);
  v_.resize(longest);
  z_.resize(longest + 1);
}

void Esdf::UpdateAll(const OccupancyGrid& grid) { UpdateWhole(grid, false); }

void Esdf::UpdateWhole(const OccupancyGrid& grid, bool none_occupied) {
  TakeGeometry(grid);
  CellBox all;
  all.min = origin_;
  all.max = origin_ + size_ - Eigen::Vector3i::Ones();
  if (none_occupied) {
    // Every cell is at the cap, which is what Compute would write, without its passes over the
    // window (a new map: four UAVs' at start-up).
    std::fill(distance_.begin(), distance_.end(), CappedDistance());
  } else {
    Compute(grid, all, all);
  }
  last_region_ = all;
}

std::int64_t Esdf::Update(OccupancyGrid* grid) {
  CANOPY_REQUIRE(grid != nullptr, "grid is null");
  if (grid->window_version() != grid_version_ || grid->size_cells() != size_ ||
      grid->resolution() != resolution_ || grid->window_origin() != origin_) {
    grid->TakeChangedRegion();
    UpdateAll(*grid);
    return size_.prod();
  }
  const CellBox changed = grid->TakeChangedRegion();
  if (changed.empty()) {
    last_region_ = CellBox();
    return 0;
  }
  const int r = static_cast<int>(std::ceil(params_.max_distance / resolution_ - 1e-9));
  const Eigen::Vector3i lo = origin_;
  const Eigen::Vector3i hi = origin_ + size_ - Eigen::Vector3i::Ones();
  CellBox write;
  write.min = (changed.min.array() - r).matrix().cwiseMax(lo);
  write.max = (changed.max.array() + r).matrix().cwiseMin(hi);
  CellBox compute;
  compute.min = (write.min.array() - r).matrix().cwiseMax(lo);
  compute.max = (write.max.array() + r).matrix().cwiseMin(hi);
  Compute(*grid, compute, write);
  last_region_ = write;
  return (write.max - write.min + Eigen::Vector3i::Ones()).cast<std::int64_t>().prod();
}

// Felzenszwalb & Huttenlocher (2012), Algorithm 1: lower envelope of parabolas
// (q - p)^2 + f(p). Parabolas whose vertex is at or above the cap cannot bring any value below
// it and are skipped, so the capped result is exact. Values are exact integers (squared cell
// distances) and every intersection is a correctly rounded quotient of exact integers, so the
// envelope is the exact one.
void Esdf::Transform1d(std::int32_t* f, int n, std::ptrdiff_t stride) {
  int present = 0;
  std::int32_t any = 0;
  for (int q = 0; q < n; ++q) {
    const std::int32_t value = f[q * stride];
    // Branch-free compaction of the present parabolas (written always, kept when present).
    v_[present] = q;
    row_[present] = static_cast<double>(value) + static_cast<double>(q) * q;
    present += value != kAbsent ? 1 : 0;
    any |= value;
  }
  const bool all_zero = any == 0;
  if (all_zero) return;
  if (present == 0) return;  // every value is already the cap
  // row_[j] = f(v_[j]) + v_[j]^2 for the present parabolas, in order; build the envelope in
  // place over them (parabolas [0, k] kept in v_ / row_, boundaries z_).
  int k = 0;
  z_[0] = -kInf;
  z_[1] = kInf;
  for (int j = 1; j < present; ++j) {
    const int q = v_[j];
    const double fq = row_[j];
    double s = 0.0;
    while (true) {
      s = (fq - row_[k]) / (2.0 * (q - v_[k]));
      if (s <= z_[k]) {
        --k;  // z_[0] = -inf, so k stays >= 0.
      } else {
        break;
      }
    }
    ++k;
    v_[k] = q;
    row_[k] = fq;
    z_[k] = s;
    z_[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z_[k + 1] < q) ++k;
    const int p = v_[k];
    // f(p) + (q - p)^2 = row_[k] - p^2 + (q - p)^2 = row_[k] + q (q - 2p), exactly.
    const double value = row_[k] + static_cast<double>(q) * (q - 2 * p);
    f[q * stride] = value < cap2_ ? static_cast<std::int32_t>(value) : kAbsent;
  }
}

// On the negative field a free cell holds 0 (it is its own nearest free cell) and an occupied
// one a positive value or kAbsent. For a cell of a run of occupied cells [a, b] the free cells
// a - 1 and b + 1 (where they exist) are nearer than anything beyond them and the values there
// are >= 0, so nothing outside [a - 1, b + 1] can win: each run's transform over that span
// equals the whole column's, at a fraction of the parabolas.
void Esdf::TransformNegative(std::int32_t* f, int n, std::ptrdiff_t stride) {
  int q = 0;
  while (q < n) {
    if (f[q * stride] == 0) {
      ++q;
      continue;
    }
    const int a = q;
    while (q < n && f[q * stride] != 0) ++q;
    const int lo = std::max(a - 1, 0);
    const int hi = std::min(q, n - 1);  // q = b + 1
    if (hi - lo + 1 <= kShortSpan) {
      MinPlusShort(f + lo * stride, hi - lo + 1, stride);
    } else {
      Transform1d(f + lo * stride, hi - lo + 1, stride);
    }
  }
}

// Transform1d's result by the minimum over every pair: the envelope is exact, so the integers
// are the same, and for a trunk's few cells the n^2 adds cost less than the envelope's
// divisions.
void Esdf::MinPlusShort(std::int32_t* f, int n, std::ptrdiff_t stride) const {
  CANOPY_CHECK(n <= kShortSpan);
  std::int64_t in[kShortSpan];
  for (int p = 0; p < n; ++p) in[p] = f[p * stride];
  for (int q = 0; q < n; ++q) {
    std::int64_t best = std::numeric_limits<std::int64_t>::max();
    for (int p = 0; p < n; ++p) {
      if (in[p] == kAbsent) continue;
      const std::int64_t d = q - p;
      best = std::min(best, in[p] + d * d);
    }
    f[q * stride] = static_cast<double>(best) < cap2_ ? static_cast<std::int32_t>(best) : kAbsent;
  }
}

template <class F>
void Esdf::ForEachRowPiece(const Eigen::Vector3i& first, int width, F&& f) const {
  const int n0 = size_.x();
  const int sx0 = StorageCoordinate(0, first.x() - origin_.x());
  const int row_start = StorageIndex(first) - sx0;
  for (int x = 0, sx = sx0; x < width; sx = 0) {
    const int piece = std::min(width - x, n0 - sx);
    f(x, row_start + sx, piece);
    x += piece;
  }
}

Esdf::Fields& Esdf::ScratchFields() {
  thread_local Fields fields;
  return fields;
}

void Esdf::DistanceRows(const OccupancyGrid& grid, const CellBox& compute, int z) {
  Fields& fields = ScratchFields();
  const Eigen::Vector3i m = compute.max - compute.min + Eigen::Vector3i::Ones();
  const int nx = m.x();
  occupied_.resize(nx);
  std::size_t i = static_cast<std::size_t>(z) * nx * m.y();
  // Squared distance in a row to the nearest source cell (occupied for the positive field, free
  // for the negative one), or kAbsent at or beyond the cap: sources in runs are written as they
  // come, the gap to the next source (found by memchr) in one loop of the distance to the nearer
  // end.
  const auto cap2 = static_cast<std::int64_t>(std::ceil(cap2_));  // v < cap2_ <=> v < ceil
  // T: int32 with kAbsent, or int16 with kAbsent16 (the windowed path).
  auto sweep = [&]<class T>(T* out, std::uint8_t source, T absent) {
    auto value = [cap2, absent](int d) {
      const std::int64_t d2 = static_cast<std::int64_t>(d) * d;
      return d2 < cap2 ? static_cast<T>(d2) : absent;
    };
    const std::uint8_t* src = occupied_.data();
    int prev = -1;  // the last source, -1 while none
    int x = 0;
    while (x < nx) {
      if (src[x] == source) {
        out[x] = 0;
        prev = x++;
        continue;
      }
      const void* found = std::memchr(src + x, source, static_cast<std::size_t>(nx - x));
      const int next =
          found != nullptr ? static_cast<int>(static_cast<const std::uint8_t*>(found) - src) : nx;
      if (prev < 0 && next == nx) {
        std::fill(out + x, out + nx, absent);  // no source in the row
      } else if (prev < 0) {
        for (int g = x; g < next; ++g) out[g] = value(next - g);
      } else if (next == nx) {
        for (int g = x; g < next; ++g) out[g] = value(g - prev);
      } else {
        for (int g = x; g < next; ++g) out[g] = value(std::min(g - prev, next - g));
      }
      x = next;
    }
  };
  const float* log_odds = grid.log_odds_storage().data();
  const float threshold = grid.occupied_threshold();  // OccupiedAt: log-odds > threshold
  const bool windowed = Windowed();
  {
    for (int y = 0; y < m.y(); ++y, i += nx) {
      const Eigen::Vector3i first(compute.min.x(), compute.min.y() + y, compute.min.z() + z);
      std::uint8_t any = 0;
      ForEachRowPiece(first, nx, [&](int x, int index, int piece) {
        const float* l = log_odds + index;
        std::uint8_t* occupied = occupied_.data() + x;
        for (int k = 0; k < piece; ++k) {
          occupied[k] = l[k] > threshold ? 1 : 0;
          any |= occupied[k];
        }
      });
      row_present_x_[static_cast<std::size_t>(z) * m.y() + y] = any;
      if (any == 0) {  // all free: no occupied source, every free cell its own
        if (windowed) {
          std::fill(fields.positive16.data() + i, fields.positive16.data() + i + nx, kAbsent16);
        } else {
          std::fill(fields.positive.data() + i, fields.positive.data() + i + nx, kAbsent);
        }
        std::fill(fields.negative.data() + i, fields.negative.data() + i + nx, 0);
        continue;
      }
      std::uint8_t* flag_y = column_y_.data() + static_cast<std::size_t>(z) * nx;
      std::uint8_t* flag_z = column_z_.data() + static_cast<std::size_t>(y) * nx;
      for (int x = 0; x < nx; ++x) {
        flag_y[x] |= occupied_[x];
        flag_z[x] |= occupied_[x];
      }
      if (windowed) {
        sweep(fields.positive16.data() + i, 1, kAbsent16);
      } else {
        sweep(fields.positive.data() + i, 1, kAbsent);
      }
      sweep(fields.negative.data() + i, 0, kAbsent);
    }
  }
}

void Esdf::Compute(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write) {
  const ComputeShape shape = PrepareCompute(compute, write);
  XyPasses(grid, compute, shape);
  // The z pass and the signed distances, slab by slab of constant y (in cache together).
  for (int y = shape.w0.y(); y <= shape.w1.y(); ++y) {
    ZPassOfSlab(shape, y);
    WriteSlab(grid, compute, write, shape, y);
  }
}

Esdf::ComputeShape Esdf::PrepareCompute(const CellBox& compute, const CellBox& write) {
  Fields& fields = ScratchFields();
  ComputeShape shape;
  shape.m = compute.max - compute.min + Eigen::Vector3i::Ones();
  const Eigen::Vector3i& m = shape.m;
  const std::size_t total = static_cast<std::size_t>(m.prod());
  fields.negative.resize(total);
  shape.sy = m.x();
  shape.sz = static_cast<std::ptrdiff_t>(m.x()) * m.y();
  // Only the written cells need the final pass, and only their x range the y pass.
  shape.w0 = write.min - compute.min;
  shape.w1 = write.max - compute.min;
  shape.width = shape.w1.x() - shape.w0.x() + 1;
  column_y_.assign(static_cast<std::size_t>(m.z()) * m.x(), 0);
  column_z_.assign(static_cast<std::size_t>(m.y()) * m.x(), 0);
  // Values below the cap: squared distances < cap2 (integers), < ceil(cap2_) as an integer.
  shape.cap2_16 = static_cast<std::int16_t>(std::ceil(cap2_));     // used when windowed
  row_present_x_.resize(static_cast<std::size_t>(m.z()) * m.y());  // DistanceRows writes it
  if (Windowed()) {
    fields.positive16.resize(total);
    fields.positive16_y.resize(total);
    slab16_.resize(static_cast<std::size_t>(m.z()) * shape.width);
    row_present_y_.resize(static_cast<std::size_t>(m.z()) * m.y());
  } else {
    fields.positive.resize(total);
  }
  return shape;
}

void Esdf::XyPasses(const OccupancyGrid& grid, const CellBox& compute, const ComputeShape& shape) {
  Fields& fields = ScratchFields();
  const Eigen::Vector3i& m = shape.m;
  const Eigen::Vector3i& w0 = shape.w0;
  const Eigen::Vector3i& w1 = shape.w1;
  const std::ptrdiff_t sy = shape.sy;
  const std::ptrdiff_t sz = shape.sz;
  const bool windowed = Windowed();
  std::int32_t* pos = fields.positive.data();
  std::int32_t* neg = fields.negative.data();
  // Plane by plane, while the plane is in cache. The negative field is 0 at every free cell
  // after every pass (a free cell is its own nearest free cell), so only columns holding an
  // occupied cell can change there.
  for (int z = 0; z < m.z(); ++z) {
    DistanceRows(grid, compute, z);  // the x pass, straight from the grid
    const std::uint8_t* flag = column_y_.data() + static_cast<std::size_t>(z) * m.x();
    if (windowed) {
      const std::size_t plane = static_cast<std::size_t>(z) * sz + w0.x();
      const std::size_t rows = static_cast<std::size_t>(z) * m.y();
      MinPlusRows(fields.positive16.data() + plane, sy, row_present_x_.data() + rows, m.y(),
                  fields.positive16_y.data() + plane, sy, row_present_y_.data() + rows, w0.y(),
                  w1.y() + 1, shape.width, shape.cap2_16, kAbsent16);
    }
    for (int x = w0.x(); x <= w1.x(); ++x) {
      if (!windowed) Transform1d(pos + z * sz + x, m.y(), sy);
      if (flag[x] != 0) TransformNegative(neg + z * sz + x, m.y(), sy);
    }
  }
}

void Esdf::ZPassOfSlab(const ComputeShape& shape, int y) {
  Fields& fields = ScratchFields();
  const Eigen::Vector3i& m = shape.m;
  const Eigen::Vector3i& w0 = shape.w0;
  const Eigen::Vector3i& w1 = shape.w1;
  const std::ptrdiff_t sy = shape.sy;
  const std::ptrdiff_t sz = shape.sz;
  const bool windowed = Windowed();
  const std::uint8_t* flag = column_z_.data() + static_cast<std::size_t>(y) * m.x();
  if (windowed) {
    slab_in_present_.resize(m.z());
    slab_out_present_.resize(m.z());
    for (int z = 0; z < m.z(); ++z) {
      slab_in_present_[z] = row_present_y_[static_cast<std::size_t>(z) * m.y() + y];
    }
    MinPlusRows(fields.positive16_y.data() + y * sy + w0.x(), sz, slab_in_present_.data(), m.z(),
                slab16_.data(), shape.width, slab_out_present_.data(), w0.z(), w1.z() + 1,
                shape.width, shape.cap2_16, kAbsent16);
  }
  std::int32_t* pos = fields.positive.data();
  std::int32_t* neg = fields.negative.data();
  for (int x = w0.x(); x <= w1.x(); ++x) {
    if (!windowed) Transform1d(pos + y * sy + x, m.z(), sz);
    if (flag[x] != 0) TransformNegative(neg + y * sy + x, m.z(), sz);
  }
}

void Esdf::WriteSlab(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write,
                     const ComputeShape& shape, int y) {
  Fields& fields = ScratchFields();
  const double dmax = params_.max_distance;
  const double capped = CappedDistance();
  const double* table = distance_of_.empty() ? nullptr : distance_of_.data();
  auto distance = [&](std::int32_t v) {
    if (v == kAbsent) return capped;
    return table != nullptr ? table[v]
                            : std::min(std::sqrt(static_cast<double>(v)) * resolution_, dmax);
  };
  const float* log_odds = grid.log_odds_storage().data();
  const float threshold = grid.occupied_threshold();
  const std::int32_t* pos = fields.positive.data();
  const std::int32_t* neg = fields.negative.data();
  const int width = shape.width;
  const bool windowed = Windowed();
  const int gy = compute.min.y() + y;
  for (int gz = write.min.z(); gz <= write.max.z(); ++gz) {
    const std::size_t local0 = static_cast<std::size_t>(shape.w0.x()) +
                               static_cast<std::size_t>(y) * shape.sy +
                               static_cast<std::size_t>(gz - compute.min.z()) * shape.sz;
    const std::int32_t* nrow = neg + local0;
    // prow: the positive field of this row (T, with `absent` for none below the cap).
    auto write_row = [&]<class T>(const T* prow, T absent) {
      ForEachRowPiece(Eigen::Vector3i(write.min.x(), gy, gz), width,
                      [&](int x, int idx0, int piece) {
                        for (int k = 0; k < piece; ++k) {
                          const int idx = idx0 + k;
                          const T p = prow[x + k];
                          distance_[idx] = log_odds[idx] > threshold ? -distance(nrow[x + k])
                                           : p == absent             ? capped
                                                                     : distance(p);
                        }
                      });
    };
    if (windowed) {  // the slab's
      const int z = gz - compute.min.z();
      if (slab_out_present_[static_cast<std::size_t>(z)] == 0) {
        // No value below the cap in the row, so no occupied cell either (an occupied cell is
        // at 0 from itself): every cell is the cap, without reading the grid.
        ForEachRowPiece(
            Eigen::Vector3i(write.min.x(), gy, gz), width,
            [&](int, int idx0, int piece) { std::fill_n(distance_.data() + idx0, piece, capped); });
        continue;
      }
      write_row(slab16_.data() + static_cast<std::size_t>(z) * width, kAbsent16);
    } else {  // the z pass's, in place
      write_row(pos + local0, kAbsent);
    }
  }
}

double Esdf::CellDistance(const Eigen::Vector3i& cell) const {
  const Eigen::Vector3i off = cell - origin_;
  if ((off.array() < 0).any() || (off.array() >= size_.array()).any()) {
    return params_.max_distance;
  }
  return distance_[StorageIndex(cell)];
}

bool Esdf::InMap(const Eigen::Vector3d& p_W) const {
  return p_W.allFinite() && (p_W.array() >= MapMin().array()).all() &&
         (p_W.array() < MapMax().array()).all();
}

Eigen::Vector3d Esdf::MapMin() const { return origin_.cast<double>() * resolution_; }

Eigen::Vector3d Esdf::MapMax() const {
  return (origin_ + size_).cast<double>() * resolution_;
}

double Esdf::Distance(const Eigen::Vector3d& p_W) const {
  return DistanceAndGradient(p_W, nullptr);
}

double Esdf::DistanceAndGradient(const Eigen::Vector3d& p_W, Eigen::Vector3d* gradient_W) const {
  CANOPY_REQUIRE(p_W.allFinite(), "p_W is not finite");
  // Continuous coordinate in which window cell i has its centre at i.
  int i0[3];
  double t[3];
  bool clamped[3];
  for (int a = 0; a < 3; ++a) {
    double u = p_W[a] / resolution_ - 0.5 - origin_[a];
    const double hi = size_[a] - 1.0;
    clamped[a] = !(u >= 0.0 && u <= hi);
    u = std::clamp(u, 0.0, hi);
    i0[a] = std::min(static_cast<int>(std::floor(u)), size_[a] - 2);
    t[a] = u - i0[a];
  }
  // The two storage planes of each axis, once per plane rather than per corner.
  int s[3][2];
  for (int a = 0; a < 3; ++a) {
    for (int d = 0; d < 2; ++d) s[a][d] = StorageCoordinate(a, i0[a] + d);
  }
  double c[2][2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      const int row = size_[0] * (s[1][dy] + size_[1] * s[2][dz]);
      for (int dx = 0; dx < 2; ++dx) c[dx][dy][dz] = distance_[s[0][dx] + row];
    }
  }
  const double tx = t[0], ty = t[1], tz = t[2];
  // Interpolate along x, then y, then z.
  const double c00 = c[0][0][0] * (1 - tx) + c[1][0][0] * tx;
  const double c10 = c[0][1][0] * (1 - tx) + c[1][1][0] * tx;
  const double c01 = c[0][0][1] * (1 - tx) + c[1][0][1] * tx;
  const double c11 = c[0][1][1] * (1 - tx) + c[1][1][1] * tx;
  const double c0 = c00 * (1 - ty) + c10 * ty;
  const double c1 = c01 * (1 - ty) + c11 * ty;
  const double value = c0 * (1 - tz) + c1 * tz;
  if (gradient_W != nullptr) {
    const double ddx00 = c[1][0][0] - c[0][0][0];
    const double ddx10 = c[1][1][0] - c[0][1][0];
    const double ddx01 = c[1][0][1] - c[0][0][1];
    const double ddx11 = c[1][1][1] - c[0][1][1];
    const double gx = ((ddx00 * (1 - ty) + ddx10 * ty) * (1 - tz) +
                       (ddx01 * (1 - ty) + ddx11 * ty) * tz);
    const double gy = (c10 - c00) * (1 - tz) + (c11 - c01) * tz;
    const double gz = c1 - c0;
    *gradient_W = Eigen::Vector3d(clamped[0] ? 0.0 : gx, clamped[1] ? 0.0 : gy,
                                  clamped[2] ? 0.0 : gz) / resolution_;
  }
  return value;
}

}  // namespace canopy::planner::mapping
