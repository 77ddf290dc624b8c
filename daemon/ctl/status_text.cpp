// Terminal rendering of DaemonStatus for `antiswayctl status`.
#include <cinttypes>
#include <cstdio>
#include <string>

#include "daemon/ctl/status.hpp"

namespace antisway::ctl {
namespace {

// Durations in the unit that keeps three significant digits readable: ns, us, ms or s.
std::string format_duration_ns(std::int64_t ns) {
  char buf[32];
  const double v = static_cast<double>(ns);
  if (ns < 0) return "-";
  if (ns < 1'000) {
    std::snprintf(buf, sizeof buf, "%" PRId64 " ns", ns);
  } else if (ns < 1'000'000) {
    std::snprintf(buf, sizeof buf, "%.1f us", v / 1e3);
  } else if (ns < 1'000'000'000) {
    std::snprintf(buf, sizeof buf, "%.2f ms", v / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f s", v / 1e9);
  }
  return buf;
}

std::string format_uptime(double seconds) {
  const auto total = static_cast<std::uint64_t>(seconds < 0 ? 0 : seconds);
  char buf[48];
  const std::uint64_t d = total / 86400, h = total / 3600 % 24, m = total / 60 % 60, s = total % 60;
  if (d > 0) {
    std::snprintf(buf, sizeof buf, "%" PRIu64 "d %02" PRIu64 "h%02" PRIu64 "m%02" PRIu64 "s", d, h,
                  m, s);
  } else {
    std::snprintf(buf, sizeof buf, "%02" PRIu64 "h%02" PRIu64 "m%02" PRIu64 "s", h, m, s);
  }
  return buf;
}

std::string format_mebibytes(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return buf;
}

std::string memory_line(const MemoryStatistics& m) {
  std::string line = "memory:   RSS " + format_mebibytes(m.rss_bytes) + " (locked " +
                     format_mebibytes(m.locked_bytes) + "), RT thread minor page faults ";
  line += m.rt_thread_minor_faults_since_settle < 0
              ? std::string("- (loop not settled yet)")
              : std::to_string(m.rt_thread_minor_faults_since_settle) + " since the loop settled";
  line += ", process " + std::to_string(m.process_minor_faults) + " minor / " +
          std::to_string(m.process_major_faults) + " major\n";
  return line;
}

std::string or_dash(std::string_view text) { return text.empty() ? "-" : std::string(text); }

std::string percentiles_line(const char* label, const LatencyPercentiles& p) {
  return std::string("  ") + label + "p50 " + format_duration_ns(p.p50_ns) + ", p99 " +
         format_duration_ns(p.p99_ns) + ", p99.9 " + format_duration_ns(p.p99_9_ns) + ", max " +
         format_duration_ns(p.max_ns) + "\n";
}

std::string node_line(const char* label, const NodeStatus& n) {
  std::string line = std::string("  ") + label;
  if (!n.present) return line + "not configured\n";
  line += "node " + std::to_string(n.node_id) + ", NMT " + or_dash(n.nmt_state.view());
  line += n.heartbeat_age_ns < 0 ? ", no heartbeat yet"
                                 : ", heartbeat " + format_duration_ns(n.heartbeat_age_ns) + " ago";
  if (!n.cia402_state.empty()) line += ", CiA 402 " + std::string(n.cia402_state.view());
  return line + "\n";
}

}  // namespace

std::string to_text(const DaemonStatus& s) {
  std::string out;
  out += "state:    " + or_dash(s.supervisor_state.view());
  if (!s.supervisor_reason.empty()) out += " (" + std::string(s.supervisor_reason.view()) + ")";
  out += "\n";
  out += "scheme:   " + or_dash(s.scheme.view()) + ", up " + format_uptime(s.uptime_s) + "\n";
  if (s.rope.configured_m > 0.0) {
    char rope[160];
    if (s.rope.estimated_m > 0.0) {
      std::snprintf(rope, sizeof rope,
                    "rope:     %.2f m configured, %.2f m from the swing (%+.0f %%), filter on "
                    "%.2f m\n",
                    s.rope.configured_m, s.rope.estimated_m,
                    100.0 * (s.rope.estimated_m - s.rope.configured_m) / s.rope.configured_m,
                    s.rope.filter_m);
    } else {
      std::snprintf(rope, sizeof rope,
                    "rope:     %.2f m configured, not estimated yet (too little swing)\n",
                    s.rope.configured_m);
    }
    out += rope;
  }
  if (s.hoist.present) {
    char numbers[128];
    std::snprintf(numbers, sizeof numbers, "rope %.3f m%s, %+.3f m/s, reference %+.3f m/s",
                  s.hoist.rope_length_m, s.hoist.rope_valid ? "" : " (not valid)",
                  s.hoist.rope_speed_mps, s.hoist.reference_mps);
    out += "hoist:    " + or_dash(s.hoist.state.view()) + ", " + numbers;
    const std::string limit(s.hoist.limit.view());
    if (!limit.empty() && limit != "none") out += ", at the " + limit;
    if (!s.hoist.last_fault.empty()) {
      out += ", last fault: " + std::string(s.hoist.last_fault.view());
    }
    out += "\n";
  }
  if (!s.degraded.empty()) {
    out += "DEGRADED: " + std::string(s.degraded.view()) +
           " (open-loop ZV-shaped reference, no sway feedback)\n";
  }
  if (!s.last_fault_reset.empty()) {
    out += "fault reset: " + std::string(s.last_fault_reset.view()) + "\n";
  }

  const std::size_t faults =
      s.fault_count < DaemonStatus::kMaxFaults ? s.fault_count : DaemonStatus::kMaxFaults;
  if (faults == 0) {
    out += "faults:   none\n";
  } else {
    out += "faults:   " + std::to_string(faults) + " active\n";
    for (std::size_t i = 0; i < faults; ++i) {
      char code[16];
      std::snprintf(code, sizeof code, "0x%04" PRIX32, s.faults[i].code);
      out += std::string("  ") + code + "  " + std::string(s.faults[i].text.view()) + "\n";
    }
  }

  out += "loop:     " + std::to_string(s.loop.ticks) + " ticks, " +
         std::to_string(s.loop.overruns) + " overruns\n";
  out += percentiles_line("wake-up latency  ", s.loop.wakeup_latency);
  out += percentiles_line("tick compute     ", s.loop.tick_compute);
  out += memory_line(s.memory);

  out += "mpc:      " + or_dash(s.mpc.solver.view()) + ", last solve " +
         format_duration_ns(s.mpc.last_solve_ns) + " (" + or_dash(s.mpc.last_status.view()) +
         "), " + std::to_string(s.mpc.solves) + " solves, " + std::to_string(s.mpc.fallbacks) +
         " fallbacks\n";

  out += "bus:      " + or_dash(s.bus.interface.view()) + " " + or_dash(s.bus.state.view()) +
         ", tx " + std::to_string(s.bus.tx_frames) + ", rx " + std::to_string(s.bus.rx_frames) +
         ", tx queue full " + std::to_string(s.bus.tx_queue_full) + " (retried " +
         std::to_string(s.bus.tx_retried) + ", dropped " + std::to_string(s.bus.tx_dropped) +
         "), error frames " + std::to_string(s.bus.error_frames) +
         (s.bus.recovery_attempts > 0
              ? ", recovery attempts " + std::to_string(s.bus.recovery_attempts)
              : std::string()) +
         "\n";

  if (s.jog.id > 0) {
    char line[256];
    std::snprintf(line, sizeof line,
                  "jog:      %u %s: %s (travel %+.4f m, sway correlation %+.2f; antiswayctl jog "
                  "prints the verdict)\n",
                  s.jog.id, std::string(s.jog.phase.view()).c_str(),
                  std::string(s.jog.reason.view()).c_str(), s.jog.travel_m, s.jog.sway_correlation);
    out += line;
  }
  out += "nodes:\n";
  out += node_line("drive         ", s.drive);
  out += node_line("inclinometer  ", s.inclinometer);
  out += node_line("io            ", s.io);
  if (s.hoist_node.present) out += node_line("hoist         ", s.hoist_node);
  return out;
}

}  // namespace antisway::ctl
