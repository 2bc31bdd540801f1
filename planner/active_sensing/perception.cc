#include "planner/active_sensing/perception.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "common/angles.h"
#include "common/check.h"

namespace canopy::planner::active_sensing {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Half-extents of the lattice box that holds the frustum at every yaw, in lattice steps.
int HorizontalSteps(const CameraFrustum& camera, double resolution) {
  return static_cast<int>(
             std::ceil(camera.max_depth / std::cos(0.5 * camera.horizontal_fov) / resolution)) +
         1;
}
int VerticalSteps(const CameraFrustum& camera, double resolution) {
  return static_cast<int>(
             std::ceil(camera.max_depth * std::tan(0.5 * camera.VerticalFov()) / resolution)) +
         1;
}

// Remembers the entropy of the last few distinct keys (probabilities, or log-odds read as
// ProbabilityOfLogOdds): a map holds few distinct values (unknown, clamped free, clamped
// occupied), so most cells skip the logarithms. `entropy(key)` gives a key's entropy.
template <class Key, double (*entropy)(Key)>
class EntropyMemo {
 public:
  explicit EntropyMemo(Key first) {
    std::fill(key_, key_ + kSize, first);
    std::fill(h_, h_ + kSize, entropy(first));
  }
  double operator()(Key key) {
    if (key == key_[next_]) return h_[next_];  // Most cells repeat the previous one's value.
    for (int k = 0; k < kSize; ++k) {
      if (key_[k] == key) {
        next_ = k;
        return h_[k];
      }
    }
    next_ = (next_ + 1) % kSize;
    key_[next_] = key;
    h_[next_] = entropy(key);
    return h_[next_];
  }

 private:
  static constexpr int kSize = 4;
  Key key_[kSize];
  double h_[kSize];
  int next_ = 0;
};

double EntropyOfLogOdds(float l) { return CellEntropy(ProbabilityOfLogOdds(l)); }

// Bounds of FrustumCellTable's arguments: bins are numbered in uint16 (runs end at num_bins),
// lattice offsets in int16.
constexpr int kMinYawBins = 8;
constexpr int kMaxYawBins = std::numeric_limits<std::uint16_t>::max();
constexpr int kMaxLatticeSteps = 32000;
// The relative margin on a column's bound of |dz| that covers the rounding of the forward
// distance f (which is <= |(dx, dy)| exactly).
constexpr double kDzBoundMargin = 1e-9;

// The yaw bins that a lattice offset can be inside at: within fov/2 + kGuardBins bins of the
// offset's bearing. The outer ones are outside the frustum, so a run never starts before the
// first candidate or ends after the last.
constexpr int kGuardBins = 2;
struct CandidateBins {
  // cos_bin[g], sin_bin[g]: cosine and sine of bin g's yaw.
  CandidateBins(const CameraFrustum& camera, double bin_width, std::vector<double> cos_bin,
                std::vector<double> sin_bin)
      : max_depth(camera.max_depth),
        tan_h(std::tan(0.5 * camera.horizontal_fov)),
        tan_v(std::tan(0.5 * camera.VerticalFov())),
        bin_width(bin_width),
        num_bins(static_cast<int>(cos_bin.size())),
        half_candidates(static_cast<int>(std::ceil(0.5 * camera.horizontal_fov / bin_width)) +
                        kGuardBins),
        cos_bin(std::move(cos_bin)),
        sin_bin(std::move(sin_bin)) {}
  int num_candidates() const { return 2 * half_candidates + 1; }

  const double max_depth, tan_h, tan_v, bin_width;
  const int num_bins, half_candidates;
  const std::vector<double> cos_bin, sin_bin;
};

// One lattice column's InFrustum terms that do not depend on the level, at each candidate bin
// k: the bin, the horizontal tests (InFrustumHorizontally) and the bound f tan_v on |dz|.
struct ColumnTerms {
  explicit ColumnTerms(int num_candidates)
      : bin(static_cast<std::size_t>(num_candidates)),
        horizontal(static_cast<std::size_t>(num_candidates)),
        dz_bound(static_cast<std::size_t>(num_candidates)) {}
  std::vector<int> bin;
  std::vector<std::uint8_t> horizontal;
  std::vector<double> dz_bound;
};

// Fills *terms for the column at horizontal offset (dx, dy) (m) and returns the bound on |dz|
// beyond which no yaw sees the column: |dz| <= f tan_v, f = dx cos + dy sin <= |(dx, dy)| (with
// a relative margin for the rounding of f). InFrustum would reject those offsets at every bin.
double CalcColumnTerms(double dx, double dy, const CandidateBins& bins, ColumnTerms* terms) {
  const double bearing = std::atan2(dy, dx);
  const int centre = static_cast<int>(std::floor((bearing + std::numbers::pi) / bins.bin_width));
  const int num_bins = bins.num_bins;
  const int half_candidates = bins.half_candidates;
  const int num_candidates = bins.num_candidates();
  for (int k = 0; k < num_candidates; ++k) {
    const int g = ((centre + k - half_candidates) % num_bins + num_bins) % num_bins;
    double f = 0.0;
    terms->bin[static_cast<std::size_t>(k)] = g;
    terms->horizontal[static_cast<std::size_t>(k)] = InFrustumHorizontally(
        dx, dy, bins.cos_bin[static_cast<std::size_t>(g)],
        bins.sin_bin[static_cast<std::size_t>(g)], bins.max_depth, bins.tan_h, &f);
    terms->dz_bound[static_cast<std::size_t>(k)] = f * bins.tan_v;
  }
  return std::hypot(dx, dy) * bins.tan_v * (1.0 + kDzBoundMargin);
}

// The runs of candidate bins where the column's offset at height |dz| = abs_dz is inside
// (InFrustum's own terms), in a Cell whose other fields are left at their defaults.
FrustumCellTable::Cell RunsAtHeight(double abs_dz, const ColumnTerms& terms) {
  FrustumCellTable::Cell runs;
  bool in_run = false;
  int previous_g = -1;
  const std::size_t num_candidates = terms.bin.size();
  for (std::size_t k = 0; k < num_candidates; ++k) {
    const int g = terms.bin[k];
    const bool inside = terms.horizontal[k] != 0 && abs_dz <= terms.dz_bound[k];
    // A run is split where the bin index wraps from num_bins - 1 to 0.
    if (in_run && (!inside || g != previous_g + 1)) {
      runs.end[runs.num_runs - 1] = static_cast<std::uint16_t>(previous_g + 1);
      in_run = false;
    }
    if (inside && !in_run) {
      CANOPY_CHECK(runs.num_runs < FrustumCellTable::kMaxRuns);
      runs.begin[runs.num_runs++] = static_cast<std::uint16_t>(g);
      in_run = true;
    }
    previous_g = g;
  }
  CANOPY_CHECK(!in_run);  // The last candidate bin is outside the frustum.
  return runs;
}

// Stacks the one-offset `cell` onto the stack `below` and returns true when `cell` is the next
// level of the same column and inside at the same bins (and the count has room); else false.
bool StackOnto(const FrustumCellTable::Cell& cell, FrustumCellTable::Cell* below) {
  bool same = below->i == cell.i && below->j == cell.j &&
              below->l_begin + below->l_count == cell.l_begin && below->num_runs == cell.num_runs &&
              below->l_count < std::numeric_limits<std::uint16_t>::max();
  for (int r = 0; same && r < cell.num_runs; ++r) {
    same = below->begin[r] == cell.begin[r] && below->end[r] == cell.end[r];
  }
  if (same) ++below->l_count;
  return same;
}

}  // namespace

double CameraFrustum::VerticalFov() const {
  return 2.0 * std::atan(std::tan(0.5 * horizontal_fov) / aspect_ratio);
}

void CameraFrustum::Validate() const {
  CANOPY_REQUIRE(
      std::isfinite(horizontal_fov) && horizontal_fov > 0.0 && horizontal_fov < std::numbers::pi,
      "horizontal_fov must be in (0, pi) rad, got " << horizontal_fov);
  CANOPY_REQUIRE(std::isfinite(aspect_ratio) && aspect_ratio > 0.0,
                 "aspect_ratio must be > 0, got " << aspect_ratio);
  CANOPY_REQUIRE(std::isfinite(max_depth) && max_depth > 0.0,
                 "max_depth must be > 0 m, got " << max_depth);
}

double CellEntropy(double p) {
  p = std::clamp(p, 0.0, 1.0);
  double h = 0.0;
  if (p > 0.0) h -= p * std::log(p);
  if (p < 1.0) h -= (1.0 - p) * std::log1p(-p);
  return h;
}

FrustumCellTable::FrustumCellTable(const CameraFrustum& camera, double resolution, int num_yaw_bins)
    : camera_(camera), resolution_(resolution), num_yaw_bins_(num_yaw_bins) {
  camera.Validate();
  CANOPY_REQUIRE(std::isfinite(resolution) && resolution > 0.0,
                 "resolution must be > 0 m, got " << resolution);
  CANOPY_REQUIRE(num_yaw_bins >= kMinYawBins && num_yaw_bins <= kMaxYawBins,
                 "num_yaw_bins must be in [" << kMinYawBins << ", " << kMaxYawBins << "], got "
                                             << num_yaw_bins);
  const int nh = HorizontalSteps(camera, resolution);
  const int nv = VerticalSteps(camera, resolution);
  CANOPY_REQUIRE(nh < kMaxLatticeSteps && nv < kMaxLatticeSteps,
                 "max_depth / resolution too large for the table: " << camera.max_depth << " / "
                                                                    << resolution);
  bin_width_ = kTwoPi / num_yaw_bins;
  const int num_bins = num_yaw_bins;
  std::vector<double> cos_bin(static_cast<std::size_t>(num_bins));
  std::vector<double> sin_bin(static_cast<std::size_t>(num_bins));
  for (int g = 0; g < num_bins; ++g) {
    cos_bin[static_cast<std::size_t>(g)] = std::cos(BinYaw(g));
    sin_bin[static_cast<std::size_t>(g)] = std::sin(BinYaw(g));
  }
  const CandidateBins bins(camera, bin_width_, std::move(cos_bin), std::move(sin_bin));
  std::vector<int> per_bin_diff(static_cast<std::size_t>(num_bins) + 1, 0);
  // The levels l and -l (the same |dz|) are inside at the same bins, so each column's runs are
  // found once per |l|.
  ColumnTerms terms(bins.num_candidates());
  std::vector<Cell> runs_of_level(static_cast<std::size_t>(nv) + 1);  // by |l|: runs only
  std::vector<std::uint8_t> level_done(static_cast<std::size_t>(nv) + 1);
  for (int i = -nh; i <= nh; ++i) {
    for (int j = -nh; j <= nh; ++j) {
      if (i == 0 && j == 0) continue;
      const double dz_max = CalcColumnTerms(i * resolution, j * resolution, bins, &terms);
      std::fill(level_done.begin(), level_done.end(), 0);
      for (int l = -nv; l <= nv; ++l) {
        const double dz = l * resolution;
        if (std::abs(dz) > dz_max) continue;
        const std::size_t abs_l = static_cast<std::size_t>(std::abs(l));
        if (level_done[abs_l] == 0) {
          level_done[abs_l] = 1;
          runs_of_level[abs_l] = RunsAtHeight(dz < 0.0 ? -dz : dz, terms);
        }
        const Cell& runs = runs_of_level[abs_l];
        if (runs.num_runs == 0) continue;
        for (int r = 0; r < runs.num_runs; ++r) {
          ++per_bin_diff[runs.begin[r]];
          --per_bin_diff[runs.end[r]];
        }
        ++num_offsets_;
        Cell cell = runs;
        cell.i = static_cast<std::int16_t>(i);
        cell.j = static_cast<std::int16_t>(j);
        cell.l_begin = static_cast<std::int16_t>(l);
        cell.l_count = 1;
        if (cells_.empty() || !StackOnto(cell, &cells_.back())) cells_.push_back(cell);
      }
    }
  }
  stacks_.reserve(cells_.size());
  for (const Cell& c : cells_) stacks_.push_back(LatticeStack{c.i, c.j, c.l_begin, c.l_count});
  cells_per_bin_.resize(static_cast<std::size_t>(num_bins));
  int running = 0;
  double sum = 0.0;
  for (int g = 0; g < num_bins; ++g) {
    running += per_bin_diff[static_cast<std::size_t>(g)];
    cells_per_bin_[static_cast<std::size_t>(g)] = running;
    sum += running;
  }
  mean_cells_per_bin_ = sum / num_bins;
}

double FrustumCellTable::BinYaw(int g) const { return -std::numbers::pi + (g + 0.5) * bin_width_; }

PerceptionCache::PerceptionCache(std::vector<double> bin_values) : values_(std::move(bin_values)) {
  CANOPY_REQUIRE(values_.size() >= 2, "bin_values needs >= 2 bins, got " << values_.size());
  inv_bin_width_ = static_cast<double>(values_.size()) / kTwoPi;
}

double PerceptionCache::Value(double yaw, double* derivative) const {
  CANOPY_CHECK(!values_.empty());
  const int n = static_cast<int>(values_.size());
  // Position in bins relative to bin 0's yaw, in [0, n).
  double u = (WrapAngle(yaw) + std::numbers::pi) * inv_bin_width_ - 0.5;
  if (u < 0.0) u += n;
  int g0 = static_cast<int>(u);
  if (g0 >= n) g0 = n - 1;
  const double s = u - g0;
  const int g1 = g0 + 1 == n ? 0 : g0 + 1;
  const double v0 = values_[static_cast<std::size_t>(g0)];
  const double v1 = values_[static_cast<std::size_t>(g1)];
  if (derivative != nullptr) *derivative = (v1 - v0) * inv_bin_width_;
  return v0 + s * (v1 - v0);
}

PerceptionCache BuildPerceptionCache(const FrustumCellTable& table, const OccupancyQuery& map,
                                     const Eigen::Vector3d& p_C_W) {
  CANOPY_REQUIRE(p_C_W.allFinite(), "p_C_W must be finite");
  const double res = table.resolution();
  CANOPY_REQUIRE(std::abs(map.resolution() - res) <= 1e-9 * res,
                 "map resolution " << map.resolution() << " m differs from the table's " << res);
  const int num_bins = table.num_yaw_bins();
  std::vector<double> diff(static_cast<std::size_t>(num_bins) + 1, 0.0);
  EntropyMemo<double, CellEntropy> entropy(0.5);  // unknown
  EntropyMemo<float, EntropyOfLogOdds> log_odds_entropy(0.0f);
  // The lattice read in chunks of stacks (a bounded buffer), each stack's entropy summed in l
  // order and added in table order.
  constexpr std::size_t kChunk = 2048;
  const std::vector<FrustumCellTable::Cell>& cells = table.cells();
  const std::vector<LatticeStack>& stacks = table.stacks();
  std::vector<double> entropies;
  std::vector<float> log_odds;
  for (std::size_t first = 0; first < cells.size(); first += kChunk) {
    const std::size_t count = std::min(kChunk, cells.size() - first);
    std::size_t values = 0;
    for (std::size_t c = first; c < first + count; ++c) values += stacks[c].l_count;
    entropies.resize(values);
    log_odds.resize(values);
    // The cells' entropies (from the log-odds where the map has them: the same probabilities,
    // one memo instead of two), then each stack's sum in l order: a loop of adds without the
    // memo's call, whose chain stays in a register (with the call in it, the sum would go
    // through memory).
    const std::span<const LatticeStack> chunk = std::span(stacks).subspan(first, count);
    double* h = entropies.data();
    if (map.OccupancyLogOddsLattice(p_C_W, res, chunk, log_odds.data())) {
      for (std::size_t v = 0; v < values; ++v) h[v] = log_odds_entropy(log_odds[v]);
    } else {
      map.OccupancyProbabilityLattice(p_C_W, res, chunk, h);
      for (std::size_t v = 0; v < values; ++v) h[v] = entropy(h[v]);
    }
    const double* p = entropies.data();
    for (std::size_t c = first; c < first + count; ++c) {
      const FrustumCellTable::Cell& cell = cells[c];
      double stack_entropy = 0.0;
      for (int l = 0; l < cell.l_count; ++l) stack_entropy += *p++;
      if (stack_entropy == 0.0) continue;
      for (int r = 0; r < cell.num_runs; ++r) {
        diff[cell.begin[r]] += stack_entropy;
        diff[cell.end[r]] -= stack_entropy;
      }
    }
  }
  std::vector<double> values(static_cast<std::size_t>(num_bins));
  double running = 0.0;
  for (int g = 0; g < num_bins; ++g) {
    running += diff[static_cast<std::size_t>(g)];
    values[static_cast<std::size_t>(g)] = running;
  }
  return PerceptionCache(std::move(values));
}

double DirectPerceptionValue(const OccupancyQuery& map, const CameraFrustum& camera,
                             const Eigen::Vector3d& p_C_W, double yaw, int* num_cells) {
  camera.Validate();
  CANOPY_REQUIRE(p_C_W.allFinite() && std::isfinite(yaw), "p_C_W and yaw must be finite");
  const double res = map.resolution();
  CANOPY_REQUIRE(std::isfinite(res) && res > 0.0, "map resolution must be > 0, got " << res);
  const int nh = HorizontalSteps(camera, res);
  const int nv = VerticalSteps(camera, res);
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  const double tan_h = std::tan(0.5 * camera.horizontal_fov);
  const double tan_v = std::tan(0.5 * camera.VerticalFov());
  double total = 0.0;
  int count = 0;
  for (int i = -nh; i <= nh; ++i) {
    for (int j = -nh; j <= nh; ++j) {
      for (int l = -nv; l <= nv; ++l) {
        const double dx = i * res;
        const double dy = j * res;
        const double dz = l * res;
        if (!InFrustum(dx, dy, dz, c, s, camera.max_depth, tan_h, tan_v)) continue;
        ++count;
        const Eigen::Vector3d p_W(p_C_W.x() + dx, p_C_W.y() + dy, p_C_W.z() + dz);
        total += CellEntropy(map.OccupancyProbability(p_W));
      }
    }
  }
  if (num_cells != nullptr) *num_cells = count;
  return total;
}

}  // namespace canopy::planner::active_sensing
