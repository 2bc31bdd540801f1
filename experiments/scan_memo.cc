#include "experiments/scan_memo.h"

#include <algorithm>

#include "common/check.h"
#include "common/wall_clock.h"

namespace canopy::experiments {

ScanMemo::ScanMemo(const planner::mapping::OccupancyGridParams& grid, int capacity)
    : grid_(grid), capacity_(static_cast<std::size_t>(capacity)) {
  grid_.Validate();
  CANOPY_REQUIRE(capacity >= 1, "capacity = " << capacity);
  entries_.reserve(capacity_);
}

planner::MapMessageResult ScanMemo::Insert(std::span<const std::uint8_t> bytes,
                                           planner::Autopilot* receiver) {
  CANOPY_REQUIRE(receiver != nullptr, "receiver is null");
  const planner::mapping::MapBuilder& map = receiver->map();
  if (map.uses_oracle() || !(map.params().grid == grid_)) return receiver->OnMapMessage(bytes);
  if (const Entry* e = Find(bytes, map.grid().window_origin())) {
    planner::MapMessageResult out = receiver->OnMapScan(e->marks);
    out.map_ms += e->walk_ms;  // the figure is this UAV's cost, as if it had walked it
    return out;
  }
  const double t0 = WallMs();
  planner::wire::Parsed<planner::mapping::ScanMarks> marks = receiver->ScanMapMessage(bytes);
  const double walk_ms = WallMs() - t0;
  if (!marks) return {false, walk_ms};
  planner::MapMessageResult out = receiver->OnMapScan(*marks);
  out.map_ms += walk_ms;
  Add({std::vector<std::uint8_t>(bytes.begin(), bytes.end()), std::move(*marks), walk_ms});
  return out;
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

}  // namespace canopy::experiments
