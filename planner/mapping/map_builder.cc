#include "planner/mapping/map_builder.h"

#include <algorithm>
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
  if (!(share_min_new_fraction >= 0.0 && share_min_new_fraction <= 1.0)) {
    throw std::invalid_argument("MapBuilderParams.share_min_new_fraction is invalid: " +
                                std::to_string(share_min_new_fraction));
  }
  if (!(share_keyframe_interval_s > 0.0) || !std::isfinite(share_keyframe_interval_s)) {
    throw std::invalid_argument("MapBuilderParams.share_keyframe_interval_s is invalid: " +
                                std::to_string(share_keyframe_interval_s));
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
// Fraction of points the grid does not explain: no occupied cell within one cell (26-
// neighbourhood) of the point's.
double NewFraction(const OccupancyGrid& grid, std::span<const Eigen::Vector3d> points) {
  if (points.empty()) return 0.0;
  std::size_t fresh = 0;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3i c = grid.CellIndex(p);
    bool explained = false;
    for (int dz = -1; dz <= 1 && !explained; ++dz) {
      for (int dy = -1; dy <= 1 && !explained; ++dy) {
        for (int dx = -1; dx <= 1 && !explained; ++dx) {
          explained = grid.CellOccupied(c + Eigen::Vector3i(dx, dy, dz));
        }
      }
    }
    fresh += explained ? 0 : 1;
  }
  return static_cast<double>(fresh) / static_cast<double>(points.size());
}

const MapBuilderParams& Validated(const MapBuilderParams& params) {
  params.Validate();
  return params;
}
}  // namespace

MapBuilder::MapBuilder(const MapBuilderParams& params, const Eigen::Vector3d& center_W)
    : params_(Validated(params)), grid_(params_.grid, center_W), esdf_(params_.esdf, grid_) {
  if (params_.share_mode == ShareMode::kGmm && params_.share_min_new_fraction > 0.0) {
    message_grid_.emplace(params_.grid, center_W);
  }
}

std::vector<std::uint8_t> MapBuilder::OnOwnFrame(double t, const Eigen::Vector3d& origin_W,
                                                 std::span<const Eigen::Vector3d> points_W,
                                                 canopy::Rng* rng,
                                                 std::span<const Eigen::Vector3d> free_ends_W) {
  CANOPY_REQUIRE(std::isfinite(t), "t is not finite: " << t);
  CANOPY_REQUIRE(origin_W.allFinite(), "origin_W is not finite");
  ++stats_.own_frames;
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
  if (params_.share_mode == ShareMode::kGmm && oracle_ == nullptr) {
    stats_.last_new_fraction = message_grid_ ? NewFraction(*message_grid_, points) : 1.0;
    const bool keyframe =
        !last_shared_t_ || t - *last_shared_t_ >= params_.share_keyframe_interval_s - 1e-9;
    if (!keyframe && stats_.last_new_fraction < params_.share_min_new_fraction) {
      // Nothing worth a message: the frame goes into the own map only.
      if (params_.own_frames_raw) {
        grid_.InsertRays(origin_W, points, VoxelDownsample(free_ends_W, params_.voxel_size));
      }
      return {};
    }
    last_shared_t_ = t;
  }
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
    if (message_grid_) InsertOwnMessage(bytes);
  } else {
    // Our own frame goes in exactly as every receiver will insert it (message_grid_ too).
    const std::optional<wire::ParseError> error = InsertParsed(bytes);
    CANOPY_CHECK_MSG(!error, "own message rejected: " << error->message);
  }
  if (params_.share_mode == ShareMode::kNone) return {};
  ++stats_.frames_shared;
  return bytes;
}

wire::Parsed<MapBuilder::ReceivedScan> MapBuilder::ParseScan(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<MessageType> type = PeekMessageType(bytes);
  if (!type) return type.error();
  ReceivedScan scan;
  if (*type == MessageType::kGmm) {
    const wire::Parsed<MapMessage> message = ParseMapMessage(bytes);
    if (!message) return message.error();
    scan.origin_W = message->sensor_origin.cast<double>();
    scan.points_W = ResampleMessage(*message);
    scan.kind = ScanPoints::kResampled;
  } else {
    const wire::Parsed<RawCloudMessage> message = ParseRawCloudMessage(bytes);
    if (!message) return message.error();
    scan.origin_W = message->sensor_origin.cast<double>();
    scan.points_W.reserve(message->points.size());
    for (const Eigen::Vector3f& p : message->points) scan.points_W.push_back(p.cast<double>());
  }
  return scan;
}

std::optional<wire::ParseError> MapBuilder::InsertParsed(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<ReceivedScan> scan = ParseScan(bytes);
  if (!scan) return scan.error();
  if (oracle_ != nullptr) return std::nullopt;  // in oracle mode parsed and counted only
  if (!message_grid_) {
    grid_.InsertRays(scan->origin_W, scan->points_W, {}, scan->kind);
    return std::nullopt;
  }
  // One walk for both grids: they share params and window origin (the marks are exact).
  const ScanMarks marks = grid_.MarkRays(scan->origin_W, scan->points_W, scan->kind);
  CANOPY_CHECK(grid_.ApplyScan(marks) && message_grid_->ApplyScan(marks));
  return std::nullopt;
}

void MapBuilder::InsertOwnMessage(std::span<const std::uint8_t> bytes) {
  const wire::Parsed<ReceivedScan> scan = ParseScan(bytes);
  CANOPY_CHECK_MSG(scan.ok(), "own message rejected: " << scan.error().message);
  message_grid_->InsertRays(scan->origin_W, scan->points_W, {}, scan->kind);
}

wire::Parsed<ScanMarks> MapBuilder::ScanMessage(std::span<const std::uint8_t> bytes) {
  CANOPY_REQUIRE(oracle_ == nullptr, "ScanMessage in oracle mode");
  const wire::Parsed<ReceivedScan> scan = ParseScan(bytes);
  if (!scan) {
    ++stats_.messages_rejected;
    return scan.error();
  }
  return grid_.MarkRays(scan->origin_W, scan->points_W, scan->kind);
}

bool MapBuilder::InsertScan(const ScanMarks& marks) {
  CANOPY_REQUIRE(oracle_ == nullptr, "InsertScan in oracle mode");
  if (!grid_.ApplyScan(marks)) return false;
  if (message_grid_) CANOPY_CHECK(message_grid_->ApplyScan(marks));
  ++stats_.messages_inserted;
  return true;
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
  if (message_grid_) message_grid_->Recenter(center_W);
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
