#pragma once
// How the logging thread words the RT loop's events (one line each, for spdlog / the journal).

#include <string>

#include "daemon/core/core_events.hpp"

namespace antisway::app {

enum class EventSeverity { kDebug, kInfo, kWarning, kError };

struct EventLine {
  EventSeverity severity = EventSeverity::kInfo;
  std::string text;
};

// `t0_ns` is the loop's time origin: the line starts with the event's time relative to it.
EventLine describe_event(const core::CoreEvent& e, std::int64_t t0_ns);

// To spdlog at the line's own severity (a fault later in the same run does not raise the level
// of the normal transitions before it).
void log_event_line(const EventLine& line);

}  // namespace antisway::app
