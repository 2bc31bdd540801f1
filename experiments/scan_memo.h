#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "planner/autopilot.h"
#include "planner/mapping/occupancy_grid.h"

namespace canopy::experiments {

/// The walks of received map messages, shared by the UAVs of one trial. Every UAV receives the
/// same messages and nearly always holds its window at the same place, so the first receiver
/// of a message walks its rays (planner::mapping::MapBuilder::ScanMessage) and every other
/// receiver whose window is at the same place applies those marks. Exact: the marks depend only
/// on the message bytes, the grid params and the window origin, all three compared in full. A
/// real UAV has nobody to share with; this exists because the swarm is simulated in one
/// process. Not synchronised: one trial runs on one thread.
class ScanMemo {
 public:
  /// Holds the last `capacity` (>= 1) scans, for maps with these grid params.
  explicit ScanMemo(const planner::mapping::OccupancyGridParams& grid, int capacity = 32);

  /// Inserts a received message into `receiver`'s map: the marks from the memo when it holds
  /// them for these bytes and the receiver's window, else walked by the receiver and stored.
  /// Maps in oracle mode and maps with other grid params take the message themselves. The time
  /// returned is the receiver's cost, the walk included when it was taken from the memo.
  planner::MapMessageResult Insert(std::span<const std::uint8_t> bytes,
                                   planner::Autopilot* receiver);

  std::int64_t hits() const { return hits_; }
  std::int64_t misses() const { return misses_; }

 private:
  struct Entry {
    std::vector<std::uint8_t> bytes;  ///< The message, as received.
    planner::mapping::ScanMarks marks;
    double walk_ms = 0.0;  ///< Wall time to parse, resample and mark it, ms.
  };
  /// The entry for these bytes made in a window at window_origin, or null.
  const Entry* Find(std::span<const std::uint8_t> bytes, const Eigen::Vector3i& window_origin);
  /// Stores an entry, replacing the oldest when full.
  void Add(Entry entry);

  planner::mapping::OccupancyGridParams grid_;
  std::vector<Entry> entries_;
  std::size_t capacity_;
  std::size_t next_ = 0;  ///< Entry Add replaces next once full.
  std::int64_t hits_ = 0, misses_ = 0;
};

}  // namespace canopy::experiments
