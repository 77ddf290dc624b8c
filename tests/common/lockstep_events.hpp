#pragma once
// Shared by the lockstep tests that time the daemon's reactions: the crane-sim time of the first
// event of a run that matches, of the first entry into a supervisor state, and of the first event
// of a kind.

#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>

#include "daemon/core/core_events.hpp"
#include "daemon/core/supervisor.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"

namespace antisway::test {

// The first event matching `match`, in crane-sim time (nullopt: none).
inline std::optional<double> first_event(const crane_sim::LockstepResult& r,
                                         const std::function<bool(const core::CoreEvent&)>& match) {
  for (const core::CoreEvent& e : r.events) {
    if (match(e)) return r.sim_time_at(e.time_ns);
  }
  return std::nullopt;
}

// The first change of the supervisor into `to` (by a transition or a fault), with that reason
// when one is given.
inline std::optional<double> entered(const crane_sim::LockstepResult& r, core::SupervisorState to,
                                     const char* reason = nullptr) {
  return first_event(r, [&](const core::CoreEvent& e) {
    return (e.kind == core::EventKind::kStateChange || e.kind == core::EventKind::kFault) &&
           e.from != e.to && e.to == static_cast<std::uint8_t>(to) &&
           (!reason || std::strcmp(e.reason, reason) == 0);
  });
}

// The first event of `kind`, with that reason when one is given.
inline std::optional<double> event_of(const crane_sim::LockstepResult& r, core::EventKind kind,
                                      const char* reason = nullptr) {
  return first_event(r, [&](const core::CoreEvent& e) {
    return e.kind == kind && (!reason || std::strcmp(e.reason, reason) == 0);
  });
}

}  // namespace antisway::test
