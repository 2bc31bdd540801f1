#pragma once

#include <string>
#include <vector>

namespace canopy::experiments {

/// What an event of events.csv records (its `type` column is EventTypeName).
enum class EventType {
  kAdopt,         ///< A UAV adopted a candidate (other: its sender).
  kPlanStatus,    ///< A UAV's formation solve failed (detail: the status).
  kNoCandidate,   ///< A UAV's tick adopted nothing and it keeps its plan.
  kBrake,         ///< A UAV's tick adopted nothing and it brakes (detail: why).
  kStop,          ///< An emergency stop by the check of the flown plan against the map.
  kRecoveryTick,  ///< An extra planning tick after a stop.
  kArrived,       ///< A UAV reached the goal.
  kCollision,     ///< A collision (other: the other UAV).
  kCrash,         ///< A UAV left the flight (collision or non-finite state).
};

/// The events.csv name: adopt, plan_status, no_candidate, brake, stop, recovery_tick, arrived,
/// collision, crash.
const char* EventTypeName(EventType type);

/// One line of events.csv.
struct Event {
  double t = 0.0;      ///< Sim time, s.
  EventType type = EventType::kAdopt;
  int agent = -1;      ///< The UAV it concerns (-1: none).
  int other = -1;      ///< The other UAV (or sender of an adopted candidate), -1: none.
  std::string detail;  ///< Free text (the last column).
};

/// The events of a trial, kept as values and as events.csv text (t, type, agent, other, detail).
class EventLog {
 public:
  EventLog();
  void Add(double t, EventType type, int agent, int other, const std::string& detail);
  const std::vector<Event>& events() const { return events_; }
  const std::string& csv() const { return csv_; }

 private:
  std::vector<Event> events_;
  std::string csv_;
};

}  // namespace canopy::experiments
