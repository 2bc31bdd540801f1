#include "planner/mapping/map_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "common/check.h"
#include "planner/mapping/resample.h"
#include "planner/mapping/voxel_downsample.h"

namespace canopy::planner::mapping {

void MapBuilderParams::Validate() const {
  if (share_mode != ShareMode::kGmm && share_mode != ShareMode::kRawCloud &&
      share_mode != ShareMode::kNone) {
    throw std::invalid_argument("MapBuilderParams.share_mode is invalid: " +
                                std::to_string(static_cast<int>(share_mode)));
  }
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size)) {
    throw std::invalid_argument("MapBuilderParams.voxel_size is invalid: " +
                                std::to_string(voxel_size));
  }
  em.Validate();
  grid.Validate();
  esdf.Validate();
}

namespace {
const MapBuilderParams& Validated(const MapBuilderParams& params) {
  params.Validate();
  return params;
}
}  // namespace

MapBuilder::MapBuilder(const MapBuilderParams& params, const Eigen::Vector3d& center_W)
    : params_(Validated(params)), grid_(params_.grid, center_W), esdf_(params_.esdf, grid_) {}

std::vector<std::uint8_t> MapBuilder::OnOwnFrame(double t, const Eigen::Vector3d& origin_W,
                                                 std::span<const Eigen::Vector3d> points_W,
                                                 canopy::Rng* rng,
                                                 std::span<const Eigen::Vector3d> free_ends_W) {
  CANOPY_REQUIRE(std::isfinite(t), "t is not finite: " << t);
  CANOPY_REQUIRE(origin_W.allFinite(), "origin_W is not finite");
  ++stats_.own_frames;
  last_reused_ms_ = 0.0;
  const std::vector<Eigen::Vector3d> points = VoxelDownsample(points_W, params_.voxel_size);
  stats_.last_num_points = static_cast<std::int64_t>(points.size());
  stats_.last_num_components = 0;
  stats_.last_em_iterations = 0;
  if (points.empty()) {
    if (oracle_ == nullptr && params_.own_frames_raw && !free_ends_W.empty()) {
      grid_.InsertRays(origin_W, {}, VoxelDownsample(free_ends_W, params_.voxel_size));
    }
    return {};
  }
  CANOPY_REQUIRE(points.size() <= kMaxMessagePoints, "too many points: " << points.size());
  const std::uint32_t sequence = next_sequence_++;
  std::vector<std::uint8_t> bytes;
  switch (params_.share_mode) {
    case ShareMode::kGmm: {
      CANOPY_REQUIRE(rng != nullptr, "rng is null");
      const EmResult fit = FitGmm(points, params_.em, rng);
      stats_.last_num_components = static_cast<int>(fit.gmm.components.size());
      stats_.last_em_iterations = fit.iterations;
      bytes = SerializeMapMessage(FromGmm(fit.gmm, params_.sender_id, sequence, t, origin_W,
                                          static_cast<std::uint32_t>(points.size())));
      break;
    }
    case ShareMode::kRawCloud:
    case ShareMode::kNone: {
      RawCloudMessage raw;
      raw.sender = params_.sender_id;
      raw.sequence = sequence;
      raw.time = t;
      raw.sensor_origin = origin_W.cast<float>();
      raw.points.reserve(points.size());
      for (const Eigen::Vector3d& p : points) raw.points.push_back(p.cast<float>());
      bytes = SerializeRawCloudMessage(raw);
      break;
    }
  }
  if (oracle_ != nullptr) {
    // The grid is the truth: the frame only makes its message.
  } else if (params_.own_frames_raw) {
    grid_.InsertRays(origin_W, points, VoxelDownsample(free_ends_W, params_.voxel_size));
  } else {
    // Our own frame goes in exactly as every receiver will insert it.
    const std::optional<wire::ParseError> error = InsertParsed(bytes);
    CANOPY_CHECK_MSG(!error, "own message rejected: " << error->message);
  }
  if (params_.share_mode == ShareMode::kNone) return {};
  return bytes;
}

ScanMemo::ScanMemo(const OccupancyGridParams& grid, int capacity)
    : grid_(grid), capacity_(static_cast<std::size_t>(capacity)) {
  grid_.Validate();
  CANOPY_REQUIRE(capacity >= 1, "capacity = " << capacity);
  entries_.reserve(capacity_);
}

const ScanMemo::Entry* ScanMemo::Find(std::span<const std::uint8_t> bytes,
                                      const Eigen::Vector3i& window_origin) {
  for (const Entry& e : entries_) {
    if (e.marks.window_origin == window_origin && e.bytes.size() == bytes.size() &&
        std::equal(e.bytes.begin(), e.bytes.end(), bytes.begin())) {
      ++hits_;
      return &e;
    }
  }
  ++misses_;
  return nullptr;
}

void ScanMemo::Add(Entry entry) {
  if (entries_.size() < capacity_) {
    entries_.push_back(std::move(entry));
  } else {
    entries_[next_] = std::move(entry);
    next_ = (next_ + 1) % capacity_;
  }
}

void MapBuilder::ShareScans(std::shared_ptr<ScanMemo> memo) {
  CANOPY_REQUIRE(memo == nullptr || memo->grid_params() == params_.grid,
                 "the memo's grid params are not this map's");
  memo_ = std::move(memo);
}

std::optional<wire::ParseError> MapBuilder::InsertParsed(std::span<const std::uint8_t> bytes) {
  last_reused_ms_ = 0.0;
  if (memo_ != nullptr && oracle_ == nullptr) {
    if (const ScanMemo::Entry* e = memo_->Find(bytes, grid_.window_origin())) {
      grid_.ApplyScan(e->marks);  // same window origin: applies
      last_reused_ms_ = e->walk_ms;
      return std::nullopt;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  Eigen::Vector3d origin_W;
  std::vector<Eigen::Vector3d> points;
  const wire::Parsed<MessageType> type = PeekMessageType(bytes);
  if (!type) return type.error();
  if (*type == MessageType::kGmm) {
    const wire::Parsed<MapMessage> message = ParseMapMessage(bytes);
    if (!message) return message.error();
    origin_W = message->sensor_origin.cast<double>();
    points = ResampleMessage(*message);
  } else {
    const wire::Parsed<RawCloudMessage> message = ParseRawCloudMessage(bytes);
    if (!message) return message.error();
    origin_W = message->sensor_origin.cast<double>();
    points.reserve(message->points.size());
    for (const Eigen::Vector3f& p : message->points) points.push_back(p.cast<double>());
  }
  if (oracle_ != nullptr) return std::nullopt;  // parsed and counted only
  if (memo_ == nullptr) {
    grid_.InsertRays(origin_W, points);
    return std::nullopt;
  }
  ScanMemo::Entry entry;
  entry.marks = grid_.MarkRays(origin_W, points);
  entry.walk_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  entry.bytes.assign(bytes.begin(), bytes.end());
  grid_.ApplyScan(entry.marks);
  memo_->Add(std::move(entry));
  return std::nullopt;
}

bool MapBuilder::OnMessage(std::span<const std::uint8_t> bytes) {
  if (InsertParsed(bytes)) {
    ++stats_.messages_rejected;
    return false;
  }
  ++stats_.messages_inserted;
  return true;
}

void MapBuilder::Recenter(const Eigen::Vector3d& center_W) {
  const Eigen::Vector3i before = grid_.window_origin();
  grid_.Recenter(center_W);
  if (oracle_ != nullptr && grid_.window_origin() != before) FillFromOracle();
}

void MapBuilder::UseOracle(std::shared_ptr<const OccupancyOracle> oracle) {
  CANOPY_REQUIRE(oracle != nullptr, "oracle is null");
  oracle_ = std::move(oracle);
  FillFromOracle();
}

void MapBuilder::FillFromOracle() {
  const Eigen::Vector3i min_cell = grid_.window_origin();
  const Eigen::Vector3i max_cell = min_cell + params_.grid.size_cells - Eigen::Vector3i::Ones();
  grid_.AssignWindow(oracle_->OccupiedCells(min_cell, max_cell, params_.grid.resolution));
}

std::int64_t MapBuilder::UpdateEsdf() { return esdf_.Update(&grid_); }

}  // namespace canopy::planner::mapping
