#pragma once

#include <string>
#include <vector>

namespace canopy::experiments {

/// One line of events.csv.
struct Event {
  double t = 0.0;      ///< Sim time, s.
  std::string type;    ///< adopt, plan_status, no_candidate, brake, stop, collision, crash, ...
  int agent = -1;      ///< The UAV it concerns (-1: none).
  int other = -1;      ///< The other UAV (or sender of an adopted candidate), -1: none.
  std::string detail;  ///< Free text (the last column).
};

/// The events of a trial, kept as values and as events.csv text (t, type, agent, other, detail).
class EventLog {
 public:
  EventLog();
  void Add(double t, const std::string& type, int agent, int other, const std::string& detail);
  const std::vector<Event>& events() const { return events_; }
  const std::string& csv() const { return csv_; }

 private:
  std::vector<Event> events_;
  std::string csv_;
};

}  // namespace canopy::experiments
