#include "planner/mapping/esdf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/check.h"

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
  UpdateAll(grid);
}

void Esdf::TakeGeometry(const OccupancyGrid& grid) {
  resolution_ = grid.resolution();
  size_ = grid.size_cells();
  origin_ = grid.window_origin();
  for (int i = 0; i < 3; ++i) base_[i] = FloorMod(origin_[i], size_[i]);
  grid_version_ = grid.window_version();
  const double cells = params_.max_distance / resolution_;
  cap2_ = cells * cells;
  distance_.assign(static_cast<std::size_t>(size_.prod()), params_.max_distance);
  const int longest = size_.maxCoeff();
  row_.resize(longest);
  v_.resize(longest);
  z_.resize(longest + 1);
}

int Esdf::StorageIndex(const Eigen::Vector3i& cell) const {
  int s[3];
  for (int i = 0; i < 3; ++i) {
    s[i] = cell[i] - origin_[i] + base_[i];
    if (s[i] >= size_[i]) s[i] -= size_[i];
  }
  return s[0] + size_[0] * (s[1] + size_[1] * s[2]);
}

void Esdf::UpdateAll(const OccupancyGrid& grid) {
  TakeGeometry(grid);
  CellBox all;
  all.min = origin_;
  all.max = origin_ + size_ - Eigen::Vector3i::Ones();
  Compute(grid, all, all);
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
// it and are skipped, so the capped result is exact.
void Esdf::Transform1d(double* f, int n, std::ptrdiff_t stride) {
  int present = 0;
  bool all_zero = true;
  for (int q = 0; q < n; ++q) {
    const double value = f[q * stride];
    row_[q] = value;
    if (value < cap2_) ++present;
    if (value != 0.0) all_zero = false;
  }
  if (all_zero) return;
  if (present == 0) {
    for (int q = 0; q < n; ++q) f[q * stride] = cap2_;
    return;
  }
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (row_[q] >= cap2_) continue;
    const double fq = row_[q] + static_cast<double>(q) * q;
    if (k < 0) {
      k = 0;
      v_[0] = q;
      z_[0] = -kInf;
      z_[1] = kInf;
      continue;
    }
    double s = 0.0;
    while (true) {
      const int p = v_[k];
      s = (fq - (row_[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
      if (s <= z_[k]) {
        --k;  // z_[0] = -inf, so k stays >= 0.
      } else {
        break;
      }
    }
    ++k;
    v_[k] = q;
    z_[k] = s;
    z_[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z_[k + 1] < q) ++k;
    const int p = v_[k];
    const double dq = static_cast<double>(q - p);
    f[q * stride] = std::min(dq * dq + row_[p], cap2_);
  }
}

void Esdf::Compute(const OccupancyGrid& grid, const CellBox& compute, const CellBox& write) {
  const Eigen::Vector3i m = compute.max - compute.min + Eigen::Vector3i::Ones();
  const std::size_t total = static_cast<std::size_t>(m.prod());
  positive_.resize(total);
  negative_.resize(total);
  std::size_t i = 0;
  for (int z = 0; z < m.z(); ++z) {
    for (int y = 0; y < m.y(); ++y) {
      for (int x = 0; x < m.x(); ++x, ++i) {
        const bool occupied =
            grid.OccupiedAt(StorageIndex(compute.min + Eigen::Vector3i(x, y, z)));
        positive_[i] = occupied ? 0.0 : kInf;
        negative_[i] = occupied ? kInf : 0.0;
      }
    }
  }
  const std::ptrdiff_t sy = m.x();
  const std::ptrdiff_t sz = static_cast<std::ptrdiff_t>(m.x()) * m.y();
  for (double* field : {positive_.data(), negative_.data()}) {
    for (int z = 0; z < m.z(); ++z) {
      for (int y = 0; y < m.y(); ++y) Transform1d(field + z * sz + y * sy, m.x(), 1);
    }
    for (int z = 0; z < m.z(); ++z) {
      for (int x = 0; x < m.x(); ++x) Transform1d(field + z * sz + x, m.y(), sy);
    }
    for (int y = 0; y < m.y(); ++y) {
      for (int x = 0; x < m.x(); ++x) Transform1d(field + y * sy + x, m.z(), sz);
    }
  }
  const double dmax = params_.max_distance;
  for (int z = write.min.z(); z <= write.max.z(); ++z) {
    for (int y = write.min.y(); y <= write.max.y(); ++y) {
      for (int x = write.min.x(); x <= write.max.x(); ++x) {
        const std::size_t local = static_cast<std::size_t>(x - compute.min.x()) +
                                  static_cast<std::size_t>(y - compute.min.y()) * sy +
                                  static_cast<std::size_t>(z - compute.min.z()) * sz;
        const int idx = StorageIndex(Eigen::Vector3i(x, y, z));
        distance_[idx] = grid.OccupiedAt(idx)
                             ? -std::min(std::sqrt(negative_[local]) * resolution_, dmax)
                             : std::min(std::sqrt(positive_[local]) * resolution_, dmax);
      }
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
  double c[2][2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const Eigen::Vector3i cell = origin_ + Eigen::Vector3i(i0[0] + dx, i0[1] + dy, i0[2] + dz);
        c[dx][dy][dz] = distance_[StorageIndex(cell)];
      }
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
