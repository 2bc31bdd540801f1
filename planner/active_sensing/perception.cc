#include "planner/active_sensing/perception.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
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

// Cell entropies are summed in fixed point, in units of 2^-40 nats (a cell's rounding is at
// most 5e-13 nats): integer sums do not depend on their order, so a stack summed cell by cell
// and the same stack taken from EntropyColumns' prefix sums are equal to the bit.
constexpr int kEntropyFractionBits = 40;
std::uint64_t QuantisedEntropy(double h) {
  return static_cast<std::uint64_t>(std::llround(std::ldexp(h, kEntropyFractionBits)));
}
double EntropyOfQuanta(std::int64_t q) {
  return std::ldexp(static_cast<double>(q), -kEntropyFractionBits);
}

// Remembers the quantised entropy of the last few distinct keys (probabilities, or log-odds read
// as ProbabilityOfLogOdds): a map holds few distinct values (unknown, clamped free, clamped
// occupied), so most cells skip the logarithms. `entropy(key)` gives a key's entropy.
template <class Key, double (*entropy)(Key)>
class EntropyMemo {
 public:
  explicit EntropyMemo(Key first) {
    std::fill(key_, key_ + kSize, first);
    std::fill(q_, q_ + kSize, QuantisedEntropy(entropy(first)));
  }
  std::uint64_t operator()(Key key) {
    if (key == key_[next_]) return q_[next_];  // Most cells repeat the previous one's value.
    for (int k = 0; k < kSize; ++k) {
      if (key_[k] == key) {
        next_ = k;
        return q_[k];
      }
    }
    next_ = (next_ + 1) % kSize;
    key_[next_] = key;
    q_[next_] = QuantisedEntropy(entropy(key));
    return q_[next_];
  }

 private:
  static constexpr int kSize = 4;
  Key key_[kSize];
  std::uint64_t q_[kSize];
  int next_ = 0;
};

double EntropyOfLogOdds(float l) { return CellEntropy(ProbabilityOfLogOdds(l)); }

// The largest box EntropyColumns reads: 2^25 cells (256 MiB of sums), a swarm spread over
// about 90 x 90 m at 0.1 m cells.
constexpr std::int64_t kMaxColumnCells = std::int64_t{1} << 25;

// Lattice reads go in chunks of this many stacks (a bounded buffer).
constexpr std::size_t kChunk = 2048;

// Reads `stacks` of the lattice p0 + resolution (i, j, l) from `map` (num_values values in all)
// and writes each value's quantised entropy consecutively, in the map's lattice order. From the
// log-odds where the map has them (the same probabilities, one memo instead of two). The
// vectors are scratch.
void ReadLatticeEntropies(const OccupancyQuery& map, const Eigen::Vector3d& p0, double resolution,
                          std::span<const LatticeStack> stacks, std::size_t num_values,
                          std::vector<float>* log_odds, std::vector<double>* probability,
                          std::uint64_t* out) {
  log_odds->resize(num_values);
  if (map.OccupancyLogOddsLattice(p0, resolution, stacks, log_odds->data())) {
    EntropyMemo<float, EntropyOfLogOdds> entropy(0.0f);
    for (std::size_t v = 0; v < num_values; ++v) out[v] = entropy((*log_odds)[v]);
    return;
  }
  probability->resize(num_values);
  map.OccupancyProbabilityLattice(p0, resolution, stacks, probability->data());
  EntropyMemo<double, CellEntropy> entropy(0.5);  // unknown
  for (std::size_t v = 0; v < num_values; ++v) out[v] = entropy((*probability)[v]);
}

// Adds a stack's entropy (quanta) to the difference array at the bins where it is inside.
void AddStack(const FrustumCellTable::Cell& cell, std::int64_t quanta, std::int64_t* diff) {
  for (int r = 0; r < cell.num_runs; ++r) {
    diff[cell.begin[r]] += quanta;
    diff[cell.end[r]] -= quanta;
  }
}

// The cache of a difference array of num_bins + 1 entries (quanta).
PerceptionCache CacheOfDifferences(std::span<const std::int64_t> diff) {
  std::vector<double> values(diff.size() - 1);
  std::int64_t running = 0;
  for (std::size_t g = 0; g + 1 < diff.size(); ++g) {
    running += diff[g];
    values[g] = EntropyOfQuanta(running);
  }
  return PerceptionCache(std::move(values));
}

void RequireTableResolution(const FrustumCellTable& table, const OccupancyQuery& map) {
  const double res = table.resolution();
  CANOPY_REQUIRE(std::abs(map.resolution() - res) <= 1e-9 * res,
                 "map resolution " << map.resolution() << " m differs from the table's " << res);
}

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
  for (const Cell& c : cells_) {
    stacks_.push_back(LatticeStack{c.i, c.j, c.l_begin, c.l_count});
    lattice_min_ = lattice_min_.cwiseMin(Eigen::Vector3i(c.i, c.j, c.l_begin));
    lattice_max_ = lattice_max_.cwiseMax(Eigen::Vector3i(c.i, c.j, c.l_begin + c.l_count - 1));
  }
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
  RequireTableResolution(table, map);
  std::vector<std::int64_t> diff(static_cast<std::size_t>(table.num_yaw_bins()) + 1, 0);
  const std::vector<FrustumCellTable::Cell>& cells = table.cells();
  const std::vector<LatticeStack>& stacks = table.stacks();
  std::vector<std::uint64_t> entropies;
  std::vector<float> log_odds;
  std::vector<double> probability;
  for (std::size_t first = 0; first < cells.size(); first += kChunk) {
    const std::size_t count = std::min(kChunk, cells.size() - first);
    std::size_t values = 0;
    for (std::size_t c = first; c < first + count; ++c) values += stacks[c].l_count;
    entropies.resize(values);
    ReadLatticeEntropies(map, p_C_W, table.resolution(), std::span(stacks).subspan(first, count),
                         values, &log_odds, &probability, entropies.data());
    // Each stack's sum in a loop of adds without the memo's call, whose chain stays in a register.
    const std::uint64_t* q = entropies.data();
    for (std::size_t c = first; c < first + count; ++c) {
      const FrustumCellTable::Cell& cell = cells[c];
      std::uint64_t stack_entropy = 0;
      for (int l = 0; l < cell.l_count; ++l) stack_entropy += *q++;
      if (stack_entropy != 0) AddStack(cell, static_cast<std::int64_t>(stack_entropy), diff.data());
    }
  }
  return CacheOfDifferences(diff);
}

EntropyColumns::EntropyColumns(const FrustumCellTable& table, const OccupancyQuery& map,
                               std::span<const Eigen::Vector3d> p_C_W)
    : table_(&table) {
  CANOPY_REQUIRE(!p_C_W.empty(), "p_C_W must hold at least one camera position");
  RequireTableResolution(table, map);
  for (std::size_t k = 0; k < p_C_W.size(); ++k) {
    CANOPY_REQUIRE(p_C_W[k].allFinite(), "p_C_W[" << k << "] must be finite");
  }
  p_ref_ = p_C_W.front();
  Eigen::Vector3i lo = Eigen::Vector3i::Zero();
  Eigen::Vector3i hi = Eigen::Vector3i::Zero();
  const bool fits = Box(table, p_ref_, p_C_W, &lo, &hi);
  CANOPY_REQUIRE(fits, "the camera positions span more than the lattice's int16 offsets");
  lo_ = lo;
  size_ = hi - lo + Eigen::Vector3i::Ones();
  CANOPY_REQUIRE(num_cells() <= kMaxColumnCells, "the camera positions span "
                                                     << num_cells() << " cells, more than "
                                                     << kMaxColumnCells);
  const std::size_t columns = static_cast<std::size_t>(size_.x()) * size_.y();
  const std::size_t levels = static_cast<std::size_t>(size_.z());
  prefix_.assign(columns * (levels + 1), 0);
  // The box's columns, read in chunks; each column's entropies go up into prefix sums.
  std::vector<LatticeStack> chunk;
  chunk.reserve(kChunk);
  std::vector<std::uint64_t> entropies;
  std::vector<float> log_odds;
  std::vector<double> probability;
  std::size_t column = 0;
  auto flush = [&] {
    if (chunk.empty()) return;
    const std::size_t values = chunk.size() * levels;
    entropies.resize(values);
    ReadLatticeEntropies(map, p_ref_, table.resolution(), chunk, values, &log_odds, &probability,
                         entropies.data());
    const std::uint64_t* q = entropies.data();
    for (std::size_t c = 0; c < chunk.size(); ++c, ++column) {
      std::uint64_t* sums = prefix_.data() + column * (levels + 1);
      for (std::size_t l = 0; l < levels; ++l) sums[l + 1] = sums[l] + *q++;
    }
    chunk.clear();
  };
  for (int a = 0; a < size_.x(); ++a) {
    for (int b = 0; b < size_.y(); ++b) {
      chunk.push_back(LatticeStack{
          static_cast<std::int16_t>(lo_.x() + a), static_cast<std::int16_t>(lo_.y() + b),
          static_cast<std::int16_t>(lo_.z()), static_cast<std::uint16_t>(levels)});
      if (chunk.size() == kChunk) flush();
    }
  }
  flush();
}

Eigen::Vector3i EntropyColumns::Offset(const Eigen::Vector3d& p_ref, double resolution,
                                       const Eigen::Vector3d& p_C_W) {
  const Eigen::Vector3d steps = (p_C_W - p_ref) / resolution;
  return Eigen::Vector3i(static_cast<int>(std::lround(steps.x())),
                         static_cast<int>(std::lround(steps.y())),
                         static_cast<int>(std::lround(steps.z())));
}

bool EntropyColumns::Box(const FrustumCellTable& table, const Eigen::Vector3d& p_ref,
                         std::span<const Eigen::Vector3d> p_C_W, Eigen::Vector3i* lo,
                         Eigen::Vector3i* hi) {
  constexpr double kMaxSteps = 30000.0;  // inside int16 with the table's extent
  Eigen::Vector3i o_lo = Eigen::Vector3i::Zero();
  Eigen::Vector3i o_hi = Eigen::Vector3i::Zero();
  for (const Eigen::Vector3d& p : p_C_W) {
    if (((p - p_ref) / table.resolution()).cwiseAbs().maxCoeff() > kMaxSteps) return false;
    const Eigen::Vector3i o = Offset(p_ref, table.resolution(), p);
    o_lo = o_lo.cwiseMin(o);
    o_hi = o_hi.cwiseMax(o);
  }
  *lo = o_lo + table.lattice_min();
  *hi = o_hi + table.lattice_max();
  return (*lo).cwiseAbs().maxCoeff() < 32767 && (*hi).cwiseAbs().maxCoeff() < 32767;
}

std::int64_t EntropyColumns::BoxCells(const FrustumCellTable& table,
                                      std::span<const Eigen::Vector3d> p_C_W) {
  if (p_C_W.empty()) return 0;
  for (const Eigen::Vector3d& p : p_C_W) {
    if (!p.allFinite()) return -1;
  }
  Eigen::Vector3i lo = Eigen::Vector3i::Zero();
  Eigen::Vector3i hi = Eigen::Vector3i::Zero();
  if (!Box(table, p_C_W.front(), p_C_W, &lo, &hi)) return -1;
  const Eigen::Vector3i size = hi - lo + Eigen::Vector3i::Ones();
  return static_cast<std::int64_t>(size.x()) * size.y() * size.z();
}

bool EntropyColumns::Worthwhile(const FrustumCellTable& table,
                                std::span<const Eigen::Vector3d> p_C_W) {
  const std::int64_t cells = BoxCells(table, p_C_W);
  return p_C_W.size() >= 2 && cells > 0 && cells <= kMaxColumnCells &&
         cells < static_cast<std::int64_t>(p_C_W.size()) * table.num_offsets();
}

Eigen::Vector3d EntropyColumns::SnapToLattice(const Eigen::Vector3d& p_C_W) const {
  CANOPY_REQUIRE(p_C_W.allFinite(), "p_C_W must be finite");
  const Eigen::Vector3i o = Offset(p_ref_, table_->resolution(), p_C_W);
  return p_ref_ + table_->resolution() * o.cast<double>();
}

PerceptionCache EntropyColumns::Cache(const Eigen::Vector3d& p_C_W) const {
  CANOPY_REQUIRE(p_C_W.allFinite(), "p_C_W must be finite");
  // The camera's offset from the box's lower corner; its table must lie inside the box.
  const Eigen::Vector3i o = Offset(p_ref_, table_->resolution(), p_C_W) - lo_;
  CANOPY_REQUIRE((o + table_->lattice_min()).minCoeff() >= 0 &&
                     ((o + table_->lattice_max()).array() < size_.array()).all(),
                 "camera position (" << p_C_W.transpose() << ") lies outside the columns' box");
  const std::size_t levels = static_cast<std::size_t>(size_.z());
  std::vector<std::int64_t> diff(static_cast<std::size_t>(table_->num_yaw_bins()) + 1, 0);
  for (const FrustumCellTable::Cell& cell : table_->cells()) {
    const std::size_t column =
        static_cast<std::size_t>(o.x() + cell.i) * static_cast<std::size_t>(size_.y()) +
        static_cast<std::size_t>(o.y() + cell.j);
    const std::uint64_t* sums = prefix_.data() + column * (levels + 1);
    const int c = o.z() + cell.l_begin;
    const std::uint64_t stack_entropy = sums[c + cell.l_count] - sums[c];
    if (stack_entropy != 0) AddStack(cell, static_cast<std::int64_t>(stack_entropy), diff.data());
  }
  return CacheOfDifferences(diff);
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
