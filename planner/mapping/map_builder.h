#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "common/random.h"
#include "planner/mapping/esdf.h"
#include "planner/mapping/gmm.h"
#include "planner/mapping/map_message.h"
#include "planner/mapping/occupancy_grid.h"
#include "planner/map_interfaces.h"

namespace canopy::planner::mapping {

/// What a UAV shares of its own frames.
enum class ShareMode {
  kGmm,       ///< A GMM message per frame (the paper's method).
  kRawCloud,  ///< The voxel-downsampled cloud (the bandwidth baseline).
  kNone,      ///< Nothing: each UAV maps only its own camera.
};

/// Settings of one UAV's map.
struct MapBuilderParams {
  std::uint32_t sender_id = 0;         ///< This UAV's id, written into its messages.
  ShareMode share_mode = ShareMode::kGmm;  ///< See ShareMode.
  /// Downsampling voxel edge before the fit (and of the raw baseline), m, > 0. 0.1 m, the
  /// grid's cell (the voxels are aligned with the cells): one point per cell the frame hits, so
  /// the own grid gets the hits of the full cloud from a third of the rays. A finer voxel
  /// brings the raw cloud's size relative to a GMM up to the paper's ratio, at more CPU per
  /// trial (the bandwidths and costs of both: docs/results.md).
  double voxel_size = 0.1;
  EmParams em;                         ///< GMM fit.
  /// kGmm: an own frame is shared only when at least this fraction of its downsampled points
  /// is new to the map the messages make (no occupied cell within one cell of it in the grid
  /// built from every message this UAV received and sent, which is what the others hold), or
  /// when share_keyframe_interval_s has passed since the last shared frame. [0, 1]; 0: every
  /// frame (and no such grid is kept).
  double share_min_new_fraction = 0.1;
  /// kGmm: the longest time between two shared frames, s, > 0 (a message lost on the way is
  /// made good by the next one within it).
  double share_keyframe_interval_s = 1.0;
  /// Own frames go into the own grid as the downsampled cloud itself (the UAV holds it; the
  /// GMM is lossy on thin, far trunks); false: through the own message exactly as a receiver
  /// rebuilds it, so that every UAV with the same messages holds a bit-identical grid.
  bool own_frames_raw = true;
  OccupancyGridParams grid;            ///< Occupancy grid window and sensor model.
  EsdfParams esdf;                     ///< Distance field.
  void Validate() const;               ///< Throws std::invalid_argument naming the bad field.
};

/// Counters of a MapBuilder.
struct MapBuilderStats {
  std::int64_t own_frames = 0;         ///< OnOwnFrame calls.
  std::int64_t frames_shared = 0;      ///< Own frames that made a message.
  double last_new_fraction = 0.0;      ///< Of the last own frame (MapBuilderParams).
  std::int64_t messages_inserted = 0;  ///< Received messages parsed and inserted.
  std::int64_t messages_rejected = 0;  ///< Received messages that failed to parse.
  int last_num_components = 0;         ///< K of the last own fit (0 when none).
  int last_em_iterations = 0;          ///< EM iterations of the last own fit.
  std::int64_t last_num_points = 0;    ///< Points after downsampling of the last own frame.
};

/// One UAV's map (the mapping part of planner::Autopilot): its own frames go in as the
/// downsampled cloud (own_frames_raw; or through its own GMM exactly as a receiver rebuilds
/// them, and then every UAV that received the same messages in the same order holds a
/// bit-identical grid), received messages are resampled (GMM) or inserted (raw cloud).
class MapBuilder {
 public:
  /// Grid window centred on center_W. Throws std::invalid_argument on bad params.
  explicit MapBuilder(const MapBuilderParams& params,
                      const Eigen::Vector3d& center_W = Eigen::Vector3d::Zero());

  /// One own camera frame (sim time t, camera position origin_W, points in W): downsample;
  /// kGmm: when the frame is worth sharing (share_min_new_fraction, share_keyframe_interval_s;
  /// else it is inserted and nothing is returned), fit (draws from rng), build the message,
  /// insert and return its bytes; kRawCloud: insert the downsampled cloud as received from the
  /// float32 message and return the raw message; kNone: insert the downsampled cloud, return
  /// nothing. A frame with no points returns nothing and changes nothing but its free rays.
  /// `free_ends_W` are the ends of the frame's rays that met nothing to map (pixels without a
  /// return within the camera's range, removed ground returns): with own_frames_raw they clear the
  /// own grid along their rays (downsampled as the points are); they are never shared. Throws
  /// std::invalid_argument on a null rng (kGmm) or non-finite input.
  std::vector<std::uint8_t> OnOwnFrame(double t, const Eigen::Vector3d& origin_W,
                                       std::span<const Eigen::Vector3d> points_W,
                                       canopy::Rng* rng,
                                       std::span<const Eigen::Vector3d> free_ends_W = {});

  /// A message received from another UAV (GMM or raw cloud): parse, resample (GMM), raycast
  /// from its sensor origin. Malformed bytes are counted in stats().messages_rejected and
  /// ignored. Returns true when the message was inserted.
  bool OnMessage(std::span<const std::uint8_t> bytes);

  /// The two steps of OnMessage apart, for a caller that walks a message once for several
  /// maps with the same grid params and window origin (UAVs simulated in one process): the
  /// marks of a received message's scan in the current window, without changing a cell, or the
  /// parse error (counted in stats().messages_rejected). Not in oracle mode.
  wire::Parsed<ScanMarks> ScanMessage(std::span<const std::uint8_t> bytes);
  /// Applies the marks of a received message (from ScanMessage of a map with the same grid
  /// params) and counts it as inserted; false, and nothing changes, when they were made for
  /// another window origin.
  bool InsertScan(const ScanMarks& marks);

  /// Moves the map window (OccupancyGrid::Recenter); the next UpdateEsdf recomputes it all.
  void Recenter(const Eigen::Vector3d& center_W);
  /// From now on the grid is the truth: every window is filled from `oracle` (non-null), and
  /// frames and messages are still fitted, parsed, counted and returned, but not inserted.
  void UseOracle(std::shared_ptr<const OccupancyOracle> oracle);
  bool uses_oracle() const { return oracle_ != nullptr; }
  /// Brings the ESDF up to date; returns the number of cells written.
  std::int64_t UpdateEsdf();

  const OccupancyGrid& grid() const { return grid_; }
  const Esdf& esdf() const { return esdf_; }
  const MapBuilderStats& stats() const { return stats_; }
  const MapBuilderParams& params() const { return params_; }
  /// Sequence number the next own frame will carry.
  std::uint32_t next_sequence() const { return next_sequence_; }

 private:
  /// A received message's sensor origin and points (GMM: resampled), W.
  struct ReceivedScan {
    Eigen::Vector3d origin_W;
    std::vector<Eigen::Vector3d> points_W;
    ScanPoints kind = ScanPoints::kMeasured;
  };
  static wire::Parsed<ReceivedScan> ParseScan(std::span<const std::uint8_t> bytes);
  /// Parses a map message and inserts its scan; the parse error when the bytes are malformed
  /// (nothing is inserted then).
  std::optional<wire::ParseError> InsertParsed(std::span<const std::uint8_t> bytes);

  MapBuilderParams params_;
  OccupancyGrid grid_;
  Esdf esdf_;
  /// The map the messages make: every received and own message, as the others insert them
  /// (null when every frame is shared). It moves with grid_, so a scan's marks apply to both.
  std::optional<OccupancyGrid> message_grid_;
  /// Inserts an own message into message_grid_ as a receiver does.
  void InsertOwnMessage(std::span<const std::uint8_t> bytes);
  MapBuilderStats stats_;
  std::uint32_t next_sequence_ = 0;
  /// Fills the window from oracle_.
  void FillFromOracle();
  std::shared_ptr<const OccupancyOracle> oracle_;
  std::optional<double> last_shared_t_;  ///< Sim time of the last shared own frame.
};

}  // namespace canopy::planner::mapping
