#include "planner/mapping/map_builder.h"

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
                                                 canopy::Rng* rng) {
  CANOPY_REQUIRE(std::isfinite(t), "t is not finite: " << t);
  CANOPY_REQUIRE(origin_W.allFinite(), "origin_W is not finite");
  ++stats_.own_frames;
  const std::vector<Eigen::Vector3d> points = VoxelDownsample(points_W, params_.voxel_size);
  stats_.last_num_points = static_cast<std::int64_t>(points.size());
  stats_.last_num_components = 0;
  stats_.last_em_iterations = 0;
  if (points.empty()) return {};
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
  if (params_.own_frames_raw) {
    grid_.InsertRays(origin_W, points);
  } else {
    // Our own frame goes in exactly as every receiver will insert it.
    InsertParsed(bytes);
  }
  if (params_.share_mode == ShareMode::kNone) return {};
  return bytes;
}

void MapBuilder::InsertParsed(std::span<const std::uint8_t> bytes) {
  if (PeekMessageType(bytes) == MessageType::kGmm) {
    const MapMessage message = ParseMapMessage(bytes);
    const std::vector<Eigen::Vector3d> samples = ResampleMessage(message);
    grid_.InsertRays(message.sensor_origin.cast<double>(), samples);
  } else {
    const RawCloudMessage message = ParseRawCloudMessage(bytes);
    std::vector<Eigen::Vector3d> points;
    points.reserve(message.points.size());
    for (const Eigen::Vector3f& p : message.points) points.push_back(p.cast<double>());
    grid_.InsertRays(message.sensor_origin.cast<double>(), points);
  }
}

bool MapBuilder::OnMessage(std::span<const std::uint8_t> bytes) {
  try {
    InsertParsed(bytes);
  } catch (const MessageError&) {
    ++stats_.messages_rejected;
    return false;
  }
  ++stats_.messages_inserted;
  return true;
}

void MapBuilder::Recenter(const Eigen::Vector3d& center_W) { grid_.Recenter(center_W); }

std::int64_t MapBuilder::UpdateEsdf() { return esdf_.Update(&grid_); }

}  // namespace canopy::planner::mapping
