#include "experiments/event_log.h"

#include <fmt/format.h>

namespace canopy::experiments {

const char* EventTypeName(EventType type) {
  switch (type) {
    case EventType::kAdopt:
      return "adopt";
    case EventType::kPlanStatus:
      return "plan_status";
    case EventType::kNoCandidate:
      return "no_candidate";
    case EventType::kBrake:
      return "brake";
    case EventType::kStop:
      return "stop";
    case EventType::kRecoveryTick:
      return "recovery_tick";
    case EventType::kArrived:
      return "arrived";
    case EventType::kCollision:
      return "collision";
    case EventType::kCrash:
      return "crash";
  }
  return "unknown";
}

EventLog::EventLog() : csv_("t,type,agent,other,detail\n") {}

void EventLog::Add(double t, EventType type, int agent, int other, const std::string& detail) {
  csv_ += fmt::format("{:.4f},{},{},{},{}\n", t, EventTypeName(type), agent, other, detail);
  events_.push_back(Event{t, type, agent, other, detail});
}

}  // namespace canopy::experiments
