#include "planner/mapping/occupancy_grid.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/check.h"
#include "common/portability.h"
#include "planner/mapping/raycast.h"

namespace canopy::planner::mapping {
namespace {

double Logit(double p) { return std::log(p / (1.0 - p)); }

int FloorMod(int a, int n) {
  const int m = a % n;
  return m < 0 ? m + n : m;
}

/// One step of +-1 along an axis of the ring buffer (n cells, storage stride `stride`): the
/// storage coordinate and the storage index.
[[gnu::always_inline]] inline void RingStep(int step, int n, int stride, int* storage, int* index) {
  *storage += step;
  *index += step * stride;
  if (*storage == n) {
    *storage = 0;
    *index -= n * stride;
  } else if (*storage < 0) {
    *storage = n - 1;
    *index += n * stride;
  }
}

}  // namespace

/// WalkCells from start to end with each cell's storage index kept up to date as it steps:
/// calls visit(index, x, y, z, steps_left) per cell in order (index -1 while the cell is outside
/// the window; x, y, z its global index). kAllInside: the caller guarantees that both ends lie
/// in the window, so every cell between does and the test is skipped.
template <bool kAllInside, class Visit>
[[gnu::always_inline]] inline void OccupancyGrid::WalkStorage(const Eigen::Vector3d& start,
                                                              const Eigen::Vector3d& end,
                                                              Visit&& visit) const {
  const Eigen::Vector3i& n = params_.size_cells;
  const int nx = n.x(), ny = n.y(), nz = n.z();
  const int stride_y = nx;
  const int stride_z = nx * ny;
  const int x0 = origin_.x(), y0 = origin_.y(), z0 = origin_.z();
  int sx = 0, sy = 0, sz = 0;  // storage coordinates
  int index = 0;
  WalkCells(start, end, params_.resolution,
            [&](int x, int y, int z, int steps_left, int axis, int step) {
              if (axis == 0) {
                RingStep(step, nx, 1, &sx, &index);
              } else if (axis == 1) {
                RingStep(step, ny, stride_y, &sy, &index);
              } else if (axis == 2) {
                RingStep(step, nz, stride_z, &sz, &index);
              } else {  // the start cell
                sx = FloorMod(x - x0 + base_.x(), nx);
                sy = FloorMod(y - y0 + base_.y(), ny);
                sz = FloorMod(z - z0 + base_.z(), nz);
                index = sx + stride_y * sy + stride_z * sz;
              }
              if constexpr (kAllInside) return visit(index, x, y, z, steps_left);
              const bool inside = static_cast<unsigned>(x - x0) < static_cast<unsigned>(nx) &&
                                  static_cast<unsigned>(y - y0) < static_cast<unsigned>(ny) &&
                                  static_cast<unsigned>(z - z0) < static_cast<unsigned>(nz);
              return visit(inside ? index : -1, x, y, z, steps_left);
            });
}

void OccupancyGridParams::Validate() const {
  auto fail = [](const char* field, const std::string& value) {
    throw std::invalid_argument(std::string("OccupancyGridParams.") + field +
                                " is invalid: " + value);
  };
  if (!(resolution > 0.0) || !std::isfinite(resolution)) fail("resolution", std::to_string(resolution));
  for (int i = 0; i < 3; ++i) {
    if (size_cells[i] < 2 || size_cells[i] > 4096) {
      fail("size_cells", std::to_string(size_cells[i]));
    }
  }
  if (static_cast<long long>(size_cells.x()) * size_cells.y() * size_cells.z() > (1LL << 30)) {
    fail("size_cells", "more than 2^30 cells");
  }
  if (!(miss_skip_distance >= 0.0 && miss_skip_distance <= 1.0)) {
    fail("miss_skip_distance", std::to_string(miss_skip_distance));
  }
  if (!(hit_thickness >= 0.0 && hit_thickness <= 2.0)) {
    fail("hit_thickness", std::to_string(hit_thickness));
  }
  if (!(trunk_fill_max_radius == 0.0 ||
        (trunk_fill_max_radius > resolution && trunk_fill_max_radius <= 5.0))) {
    fail("trunk_fill_max_radius", std::to_string(trunk_fill_max_radius));
  }
  if (!(p_hit > 0.5 && p_hit < 1.0)) fail("p_hit", std::to_string(p_hit));
  if (!(p_miss > 0.0 && p_miss < 0.5)) fail("p_miss", std::to_string(p_miss));
  if (!(p_min > 0.0 && p_min < 0.5)) fail("p_min", std::to_string(p_min));
  if (!(p_max > 0.5 && p_max < 1.0)) fail("p_max", std::to_string(p_max));
  if (!(p_occupied >= 0.5 && p_occupied < p_max)) fail("p_occupied", std::to_string(p_occupied));
  if (!(max_range > 0.0) || !std::isfinite(max_range)) fail("max_range", std::to_string(max_range));
}

void CellBox::Extend(const Eigen::Vector3i& cell) {
  if (empty()) {
    min = cell;
    max = cell;
  } else {
    min = min.cwiseMin(cell);
    max = max.cwiseMax(cell);
  }
}

OccupancyGrid::OccupancyGrid(const OccupancyGridParams& params, const Eigen::Vector3d& center_W)
    : params_(params) {
  params_.Validate();
  CANOPY_REQUIRE(center_W.allFinite(), "center_W is not finite");
  hit_log_odds_ = static_cast<float>(Logit(params_.p_hit));
  miss_log_odds_ = static_cast<float>(Logit(params_.p_miss));
  min_log_odds_ = static_cast<float>(Logit(params_.p_min));
  max_log_odds_ = static_cast<float>(Logit(params_.p_max));
  occupied_log_odds_ = static_cast<float>(Logit(params_.p_occupied));
  const std::size_t n = static_cast<std::size_t>(params_.size_cells.prod());
  log_odds_.assign(n, 0.0f);
  known_.assign(n, 0);
  update_flag_.assign(n, 0);
  origin_ = CellIndex(center_W) - params_.size_cells / 2;
  for (int i = 0; i < 3; ++i) base_[i] = FloorMod(origin_[i], params_.size_cells[i]);
}

Eigen::Vector3i OccupancyGrid::CellIndex(const Eigen::Vector3d& p_W) const {
  return (p_W / params_.resolution).array().floor().cast<int>();
}

Eigen::Vector3d OccupancyGrid::CellCenter(const Eigen::Vector3i& cell) const {
  return (cell.cast<double>().array() + 0.5) * params_.resolution;
}

bool OccupancyGrid::InWindow(const Eigen::Vector3i& cell) const {
  return ((cell - origin_).array() >= 0).all() &&
         ((cell - origin_).array() < params_.size_cells.array()).all();
}

int OccupancyGrid::StorageOffset(int axis, int g) const {
  const Eigen::Vector3i& n = params_.size_cells;
  const int offset = g - origin_[axis];
  if (static_cast<unsigned>(offset) >= static_cast<unsigned>(n[axis])) return -1;
  int s = offset + base_[axis];
  if (s >= n[axis]) s -= n[axis];
  return axis == 0 ? s : axis == 1 ? s * n.x() : s * n.x() * n.y();
}

int OccupancyGrid::StorageIndex(const Eigen::Vector3i& cell) const {
  return StorageOffset(0, cell.x()) + StorageOffset(1, cell.y()) + StorageOffset(2, cell.z());
}

Eigen::Vector3i OccupancyGrid::StorageToCell(int storage_index) const {
  const Eigen::Vector3i& n = params_.size_cells;
  const int s[3] = {storage_index % n[0], (storage_index / n[0]) % n[1],
                    storage_index / (n[0] * n[1])};
  Eigen::Vector3i cell;
  for (int i = 0; i < 3; ++i) {
    int offset = s[i] - base_[i];
    if (offset < 0) offset += n[i];
    cell[i] = origin_[i] + offset;
  }
  return cell;
}

Eigen::Vector3d OccupancyGrid::WindowMin() const {
  return origin_.cast<double>() * params_.resolution;
}

Eigen::Vector3d OccupancyGrid::WindowMax() const {
  return (origin_ + params_.size_cells).cast<double>() * params_.resolution;
}

bool OccupancyGrid::InMap(const Eigen::Vector3d& p_W) const {
  return p_W.allFinite() && InWindow(CellIndex(p_W));
}

bool OccupancyGrid::CellOccupied(const Eigen::Vector3i& cell) const {
  return InWindow(cell) && OccupiedAt(StorageIndex(cell));
}

bool OccupancyGrid::CellKnown(const Eigen::Vector3i& cell) const {
  return InWindow(cell) && known_[StorageIndex(cell)] != 0;
}

double OccupancyGrid::CellLogOdds(const Eigen::Vector3i& cell) const {
  return InWindow(cell) ? static_cast<double>(log_odds_[StorageIndex(cell)]) : 0.0;
}

double OccupancyGrid::LogOdds(const Eigen::Vector3d& p_W) const {
  return InMap(p_W) ? CellLogOdds(CellIndex(p_W)) : 0.0;
}

double OccupancyGrid::OccupancyProbability(const Eigen::Vector3d& p_W) const {
  return ProbabilityOfLogOdds(LogOdds(p_W));
}

void OccupancyGrid::OccupancyProbabilityLattice(const Eigen::Vector3d& p0, double spacing,
                                                std::span<const LatticeStack> stacks,
                                                double* out) const {
  // The log-odds of every point first (loads with no branch on their values between them, so
  // they overlap), then the probabilities, only where the log-odds change (a stack mostly
  // repeats one).
  std::size_t total = 0;
  for (const LatticeStack& s : stacks) total += s.l_count;
  thread_local std::vector<float> values;
  values.resize(total);
  OccupancyLogOddsLattice(p0, spacing, stacks, values.data());
  float last_l = 0.0f;
  double last_p = ProbabilityOfLogOdds(0.0);
  for (std::size_t k = 0; k < total; ++k) {
    const float lo_odds = values[k];
    if (lo_odds != last_l) {
      last_l = lo_odds;
      last_p = ProbabilityOfLogOdds(lo_odds);
    }
    out[k] = last_p;
  }
}

bool OccupancyGrid::OccupancyLogOddsLattice(const Eigen::Vector3d& p0, double spacing,
                                            std::span<const LatticeStack> stacks,
                                            float* out) const {
  CANOPY_REQUIRE(p0.allFinite() && std::isfinite(spacing), "lattice is not finite");
  if (stacks.empty()) return true;
  int lo[3] = {stacks[0].i, stacks[0].j, stacks[0].l_begin};
  int hi[3] = {lo[0], lo[1], lo[2]};
  for (const LatticeStack& s : stacks) {
    lo[0] = std::min<int>(lo[0], s.i);
    hi[0] = std::max<int>(hi[0], s.i);
    lo[1] = std::min<int>(lo[1], s.j);
    hi[1] = std::max<int>(hi[1], s.j);
    lo[2] = std::min<int>(lo[2], s.l_begin);
    hi[2] = std::max<int>(hi[2], s.l_begin + s.l_count - 1);
  }
  // Each lattice plane's storage offset along its axis (-1 outside the window), from the cell
  // index as CellIndex computes it (a division, then floor) at the lattice coordinate: the
  // values equal OccupancyProbability's at the same points.
  const double res = params_.resolution;
  std::vector<int> planes[3];
  for (int a = 0; a < 3; ++a) {
    std::vector<int>& offsets = planes[a];
    offsets.resize(static_cast<std::size_t>(hi[a] - lo[a] + 1));
    for (int u = lo[a]; u <= hi[a]; ++u) {
      const double coordinate = p0[a] + u * spacing;
      offsets[static_cast<std::size_t>(u - lo[a])] =
          StorageOffset(a, static_cast<int>(std::floor(coordinate / res)));
    }
  }
  // Each point's log-odds (0 outside the window, as for an unknown cell).
  const int* zs = planes[2].data();
  for (const LatticeStack& s : stacks) {
    const int sx = planes[0][static_cast<std::size_t>(s.i - lo[0])];
    const int sy = planes[1][static_cast<std::size_t>(s.j - lo[1])];
    if (sx < 0 || sy < 0) {
      out = std::fill_n(out, s.l_count, 0.0f);
      continue;
    }
    const float* column = log_odds_.data() + sx + sy;
    for (int l = s.l_begin; l < s.l_begin + s.l_count; ++l) {
      const int sz = zs[l - lo[2]];
      *out++ = sz >= 0 ? column[sz] : 0.0f;
    }
  }
  return true;
}

bool OccupancyGrid::IsOccupied(const Eigen::Vector3d& p_W) const {
  return InMap(p_W) && CellOccupied(CellIndex(p_W));
}

bool OccupancyGrid::IsKnown(const Eigen::Vector3d& p_W) const {
  return InMap(p_W) && CellKnown(CellIndex(p_W));
}

double OccupancyGrid::OccupiedDistance(const Eigen::Vector3d& p_W, double cap) const {
  const int reach = static_cast<int>(std::ceil(cap / params_.resolution));
  const Eigen::Vector3i c = CellIndex(p_W);
  double best2 = cap * cap;
  // The storage offset of each plane of the cube along each axis (-1 outside the window), so
  // the cells are read by index (the cube is 9^3 cells for the stop check's cap).
  const int side = 2 * reach + 1;
  thread_local std::vector<int> offsets;
  offsets.resize(3 * static_cast<std::size_t>(side));
  for (int a = 0; a < 3; ++a) {
    for (int k = 0; k < side; ++k) {
      offsets[static_cast<std::size_t>(a * side + k)] = StorageOffset(a, c[a] - reach + k);
    }
  }
  const int* ox = offsets.data();
  const int* oy = ox + side;
  const int* oz = oy + side;
  for (int kz = 0; kz < side; ++kz) {
    if (oz[kz] < 0) continue;
    for (int ky = 0; ky < side; ++ky) {
      if (oy[ky] < 0) continue;
      const float* row = log_odds_.data() + oz[kz] + oy[ky];
      for (int kx = 0; kx < side; ++kx) {
        if (ox[kx] < 0 || !(row[ox[kx]] > occupied_log_odds_)) continue;
        const Eigen::Vector3i cell = c + Eigen::Vector3i(kx - reach, ky - reach, kz - reach);
        best2 = std::min(best2, (CellCenter(cell) - p_W).squaredNorm());
      }
    }
  }
  return std::sqrt(best2);
}

std::vector<Eigen::Vector3i> OccupancyGrid::OccupiedCells() const {
  std::vector<Eigen::Vector3i> cells;
  const Eigen::Vector3i& n = params_.size_cells;
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3i cell = origin_ + Eigen::Vector3i(x, y, z);
        if (OccupiedAt(StorageIndex(cell))) cells.push_back(cell);
      }
    }
  }
  return cells;
}

CellBox OccupancyGrid::TakeChangedRegion() {
  const CellBox out = changed_;
  changed_ = CellBox();
  return out;
}

void OccupancyGrid::ClearStorageSlice(int axis, int slice) {
  const Eigen::Vector3i& n = params_.size_cells;
  const int a1 = (axis + 1) % 3;
  const int a2 = (axis + 2) % 3;
  int s[3];
  s[axis] = slice;
  for (int i = 0; i < n[a1]; ++i) {
    for (int j = 0; j < n[a2]; ++j) {
      s[a1] = i;
      s[a2] = j;
      const int idx = s[0] + n[0] * (s[1] + n[1] * s[2]);
      log_odds_[idx] = 0.0f;
      known_[idx] = 0;
    }
  }
}

void OccupancyGrid::Recenter(const Eigen::Vector3d& center_W) {
  CANOPY_REQUIRE(center_W.allFinite(), "center_W is not finite");
  const Eigen::Vector3i new_origin = CellIndex(center_W) - params_.size_cells / 2;
  if (new_origin == origin_) return;
  const Eigen::Vector3i& n = params_.size_cells;
  for (int axis = 0; axis < 3; ++axis) {
    const int shift = new_origin[axis] - origin_[axis];
    if (shift == 0) continue;
    // Old global indices along this axis that leave the window.
    int first = origin_[axis];
    int last = origin_[axis] + n[axis];  // exclusive
    if (std::abs(shift) < n[axis]) {
      if (shift > 0) {
        last = origin_[axis] + shift;
      } else {
        first = origin_[axis] + n[axis] + shift;
      }
    }
    for (int g = first; g < last; ++g) ClearStorageSlice(axis, FloorMod(g, n[axis]));
  }
  origin_ = new_origin;
  for (int i = 0; i < 3; ++i) base_[i] = FloorMod(origin_[i], n[i]);
  changed_ = CellBox();
  ++window_version_;
}

void OccupancyGrid::AssignWindow(std::span<const Eigen::Vector3i> occupied) {
  std::fill(log_odds_.begin(), log_odds_.end(), min_log_odds_);
  std::fill(known_.begin(), known_.end(), std::uint8_t{1});
  for (const Eigen::Vector3i& cell : occupied) {
    if (InWindow(cell)) log_odds_[StorageIndex(cell)] = max_log_odds_;
  }
  changed_ = CellBox();
  ++window_version_;
}

void OccupancyGrid::MarkScan(const Eigen::Vector3d& origin_W,
                             std::span<const Eigen::Vector3d> points_W,
                             std::span<const Eigen::Vector3d> free_ends_W, ScanPoints kind) {
  CANOPY_REQUIRE(origin_W.allFinite(), "origin_W is not finite");
  const bool fit_trunks = kind == ScanPoints::kMeasured && params_.trunk_fill_max_radius > 0.0;
  // One loop compiled per mode (the walks differ in direction and in their stop test).
  if (params_.stop_at_cleared) {
    MarkScan<true>(origin_W, points_W, true, fit_trunks);
    MarkScan<true>(origin_W, free_ends_W, false, false);
  } else {
    MarkScan<false>(origin_W, points_W, true, fit_trunks);
    MarkScan<false>(origin_W, free_ends_W, false, false);
  }
}

void OccupancyGrid::InsertRays(const Eigen::Vector3d& origin_W,
                               std::span<const Eigen::Vector3d> points_W,
                               std::span<const Eigen::Vector3d> free_ends_W, ScanPoints kind) {
  MarkScan(origin_W, points_W, free_ends_W, kind);
  std::uint8_t* update_flag = update_flag_.data();
  UpdateCells(touched_, [update_flag](std::size_t, int idx) CANOPY_ALWAYS_INLINE_LAMBDA {
    const std::uint8_t flag = update_flag[idx];
    update_flag[idx] = 0;
    return flag;
  });
  touched_.clear();
}

ScanMarks OccupancyGrid::MarkRays(const Eigen::Vector3d& origin_W,
                                  std::span<const Eigen::Vector3d> points_W, ScanPoints kind) {
  MarkScan(origin_W, points_W, {}, kind);
  ScanMarks marks;
  marks.window_origin = origin_;
  marks.cells = touched_;
  marks.flags.resize(touched_.size());
  for (std::size_t i = 0; i < touched_.size(); ++i) {
    marks.flags[i] = update_flag_[touched_[i]];
    update_flag_[touched_[i]] = 0;
  }
  touched_.clear();
  return marks;
}

bool OccupancyGrid::ApplyScan(const ScanMarks& marks) {
  CANOPY_REQUIRE(marks.cells.size() == marks.flags.size(),
                 marks.cells.size() << " cells for " << marks.flags.size() << " flags");
  if (marks.window_origin != origin_) return false;
  const std::uint8_t* flags = marks.flags.data();
  UpdateCells(marks.cells,
              [flags](std::size_t i, int) CANOPY_ALWAYS_INLINE_LAMBDA { return flags[i]; });
  return true;
}

template <class FlagOf>
[[gnu::always_inline]] inline void OccupancyGrid::UpdateCells(std::span<const int> cells,
                                                              FlagOf&& flag_of) {
  // The arrays and constants in locals (the byte stores would otherwise make the compiler reload
  // them per cell) and each cell's log-odds fetched a few cells ahead: the touched cells are
  // scattered over the window, so that load, not the arithmetic, bounds the loop.
  float* log_odds = log_odds_.data();
  std::uint8_t* known = known_.data();
  const float occupied = occupied_log_odds_;
  const float hit_step = hit_log_odds_, miss_step = miss_log_odds_;
  const float lo_clamp = min_log_odds_, hi_clamp = max_log_odds_;
  const std::size_t count = cells.size();
  constexpr std::size_t kAhead = 16;
  for (std::size_t i = 0; i < count; ++i) {
    if (i + kAhead < count) CANOPY_PREFETCH_FOR_WRITE(log_odds + cells[i + kAhead]);
    const int idx = cells[i];
    const std::uint8_t flag = flag_of(i, idx);
    // An inferred hit is for never-observed cells only, and leaves them unknown; so is a miss
    // near the end of a ray (flag 4), which makes them observed.
    if ((flag == 3 || flag == 4) && known[idx] != 0) continue;
    const float before = log_odds[idx];
    const float l =
        std::clamp(before + (flag == 2 || flag == 3 ? hit_step : miss_step), lo_clamp, hi_clamp);
    log_odds[idx] = l;
    if (flag != 3) known[idx] = 1;
    if ((l > occupied) != (before > occupied)) changed_.Extend(StorageToCell(idx));
  }
}

namespace {

// Clips the segment origin + t d, t in [t0, t1], to the box [lo, hi] (slab method); false when
// nothing of it is inside.
bool ClipToBox(const Eigen::Vector3d& origin, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
               const Eigen::Vector3d& hi, double* t0, double* t1) {
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (origin[i] < lo[i] || origin[i] > hi[i]) return false;
      continue;
    }
    double ta = (lo[i] - origin[i]) / d[i];
    double tb = (hi[i] - origin[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
    if (*t0 > *t1) return false;
  }
  return true;
}

}  // namespace

template <bool kStopAtCleared>
void OccupancyGrid::MarkScan(const Eigen::Vector3d& origin_W,
                             std::span<const Eigen::Vector3d> points_W, bool hits,
                             bool fit_trunks) {
  const double res = params_.resolution;
  const double eps = 1e-6 * res;
  const Eigen::Vector3d lo = WindowMin().array() + eps;
  const Eigen::Vector3d hi = WindowMax().array() - eps;
  const bool trunk_fill = hits && fit_trunks;
  for (const Eigen::Vector3d& p : points_W) {
    if (!p.allFinite()) continue;
    Eigen::Vector3d d = p - origin_W;
    bool hit = hits;
    const double length = d.norm();
    if (length > params_.max_range) {
      d *= params_.max_range / length;
      hit = false;
    }
    double t0 = 0.0;
    double t1 = 1.0;
    if (!ClipToBox(origin_W, d, lo, hi, &t0, &t1)) continue;
    if (t1 < 1.0) hit = false;
    const Eigen::Vector3d start = origin_W + t0 * d;
    const Eigen::Vector3d end = origin_W + t1 * d;
    const Eigen::Vector3i end_cell = CellIndex(end);
    // The clip keeps both ends eps inside the window, so the walk between them (monotone along
    // each axis) never leaves it: WalkStorage<true> skips the per-cell window test, which is
    // then redundant (RaysAreClippedToTheWindow covers the clip).
    const double skip2 = hit ? params_.miss_skip_distance * params_.miss_skip_distance : 0.0;
    // A cell more than `near` cells from end_cell along some axis has its centre more than
    // (near + 0.5) res > miss_skip_distance + res from `end`: only cells within `near` need the
    // distance test.
    const int near = static_cast<int>(std::ceil(params_.miss_skip_distance / res)) + 1;
    const int ex = end_cell.x(), ey = end_cell.y(), ez = end_cell.z();
    // Marks a cell of the ray (inside the window: start and end are); true when an earlier ray
    // of the scan had cleared it. `may_be_near`: false only where the cell is known to be more
    // than `near` cells from end_cell along some axis.
    auto mark = [&](int idx, int x, int y, int z, bool is_hit,
                    bool may_be_near) CANOPY_ALWAYS_INLINE_LAMBDA {
      if (!is_hit && skip2 > 0.0 && may_be_near && std::abs(x - ex) <= near &&
          std::abs(y - ey) <= near && std::abs(z - ez) <= near) {
        // The cell centre inline (as CellCenter computes it).
        const Eigen::Vector3i cell(x, y, z);
        if (((cell.cast<double>().array() + 0.5) * res - end.array()).matrix().squaredNorm() <
            skip2) {
          // Near the end only cells never observed get the miss (flag 4): the ray's evidence
          // is still that they are free, and only observed surfaces need the protection.
          std::uint8_t& flag = update_flag_[idx];
          if (flag == 0) {
            touched_.push_back(idx);
            flag = 4;
          } else if (flag == 3) {
            flag = 4;
          }
          return false;
        }
      }
      std::uint8_t& flag = update_flag_[idx];
      if (flag == 0) touched_.push_back(idx);
      if (is_hit) {
        flag = 2;
      } else if (flag == 0 || flag == 3 || flag == 4) {
        flag = 1;
      } else {
        return flag == 1;
      }
      return false;
    };
    if constexpr (kStopAtCleared) {
      // From the end cell back to the sensor (or the window's edge), up to a cleared cell.
      WalkStorage<true>(end, start, [&](int idx, int x, int y, int z, int) {
        return !mark(idx, x, y, z, hit && x == ex && y == ey && z == ez, true);
      });
    } else {
      // The walk ends in end_cell, and steps_left is the L1 distance to it, at most three times
      // the largest per-axis one: beyond 3 near steps no axis is within near.
      const int near_steps = 3 * near;
      WalkStorage<true>(start, end, [&](int idx, int x, int y, int z, int steps_left) {
        mark(idx, x, y, z, hit && steps_left == 0, steps_left <= near_steps);
      });
    }
    if (hit && params_.hit_thickness > 0.0) MarkBehindHit(end, d.normalized(), end_cell);
    if (hit && trunk_fill) hit_points_.push_back(end);
  }
  if (trunk_fill) {
    // After every ray of the scan: cells that a ray marked keep their marks.
    TrunkCircleParams trunk;
    trunk.cell_size = res;
    trunk.max_radius = params_.trunk_fill_max_radius;
    for (const TrunkCircle& circle : FitTrunkCircles(origin_W, hit_points_, trunk)) {
      MarkTrunkInside(circle);
    }
    hit_points_.clear();
  }
}

void OccupancyGrid::MarkTrunkInside(const TrunkCircle& circle) {
  const double res = params_.resolution;
  const double r2 = circle.radius * circle.radius;
  // The cells of the circle's bounding box over its heights.
  const Eigen::Vector3i lo = CellIndex(Eigen::Vector3d(
      circle.center_W.x() - circle.radius, circle.center_W.y() - circle.radius, circle.z_min));
  const Eigen::Vector3i hi = CellIndex(Eigen::Vector3d(
      circle.center_W.x() + circle.radius, circle.center_W.y() + circle.radius, circle.z_max));
  for (int x = lo.x(); x <= hi.x(); ++x) {
    const int offset_x = StorageOffset(0, x);
    if (offset_x < 0) continue;
    // The cell centre inline (as CellCenter computes it).
    const double dx = (x + 0.5) * res - circle.center_W.x();
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const int offset_y = StorageOffset(1, y);
      const double dy = (y + 0.5) * res - circle.center_W.y();
      if (offset_y < 0 || dx * dx + dy * dy > r2) continue;
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const int offset_z = StorageOffset(2, z);
        if (offset_z < 0) continue;
        const int idx = offset_x + offset_y + offset_z;
        std::uint8_t& flag = update_flag_[idx];
        if (flag == 0) {
          touched_.push_back(idx);
          flag = 3;
        }
      }
    }
  }
}

void OccupancyGrid::MarkBehindHit(const Eigen::Vector3d& end, const Eigen::Vector3d& direction,
                                  const Eigen::Vector3i& end_cell) {
  const Eigen::Vector3d behind = end + direction * params_.hit_thickness;
  const int ex = end_cell.x(), ey = end_cell.y(), ez = end_cell.z();
  // The walk starts in end_cell, where the ray ended: nothing to do there.
  WalkStorage<false>(end, behind, [&](int idx, int x, int y, int z, int) {
    // Observed cells too: whether the mark applies is UpdateCells' test, so that the marks
    // do not depend on the cells' state.
    if (idx < 0 || (x == ex && y == ey && z == ez)) return;
    std::uint8_t& flag = update_flag_[idx];
    if (flag == 0) {
      touched_.push_back(idx);
      flag = 3;
    }
  });
}

}  // namespace canopy::planner::mapping
