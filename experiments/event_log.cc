#include "experiments/event_log.h"

#include <fmt/format.h>

namespace canopy::experiments {

EventLog::EventLog() : csv_("t,type,agent,other,detail\n") {}

void EventLog::Add(double t, const std::string& type, int agent, int other,
                   const std::string& detail) {
  csv_ += fmt::format("{:.4f},{},{},{},{}\n", t, type, agent, other, detail);
  events_.push_back(Event{t, type, agent, other, detail});
}

}  // namespace canopy::experiments
