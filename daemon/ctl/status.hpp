// What `antiswayctl status` shows: a plain snapshot of the daemon, filled by the daemon, rendered
// as JSON by the control server and parsed back by the client.
//
// Trivially copyable on purpose (fixed-size text, no std::string), so that the RT loop may publish
// its part through a latest-value mailbox or seqlock without allocating. Texts longer than their
// buffer are truncated; all texts are NUL-terminated.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

namespace antisway::ctl {

template <std::size_t Capacity>
struct FixedText {
  std::array<char, Capacity> chars{};  // NUL-terminated

  void assign(std::string_view text) noexcept {
    std::size_t n = text.size() < Capacity - 1 ? text.size() : Capacity - 1;
    // When truncating, never cut a UTF-8 sequence in half (the JSON must stay valid UTF-8).
    if (n < text.size()) {
      while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;
    }
    for (std::size_t i = 0; i < n; ++i) chars[i] = text[i];
    chars[n] = '\0';
  }
  std::string_view view() const noexcept {
    std::size_t n = 0;
    while (n < Capacity && chars[n] != '\0') ++n;
    return {chars.data(), n};
  }
  bool empty() const noexcept { return chars[0] == '\0'; }
  friend bool operator==(const FixedText& a, const FixedText& b) noexcept {
    return a.view() == b.view();
  }
};

using ShortText = FixedText<32>;  // state names, solver names, interface names
using LongText = FixedText<96>;   // reasons and fault descriptions

struct Fault {
  std::uint32_t code = 0;  // e.g. the CANopen EMCY error code, or a daemon fault code
  LongText text;
};

struct LatencyPercentiles {
  std::int64_t p50_ns = 0;
  std::int64_t p99_ns = 0;
  std::int64_t p99_9_ns = 0;
  std::int64_t max_ns = 0;
};

struct LoopStatistics {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  LatencyPercentiles wakeup_latency;  // actual wake-up minus scheduled wake-up
  LatencyPercentiles tick_compute;    // wake-up to end of the tick's work
};

// Page faults and resident memory: the RT loop must not fault once it has settled (memory locked,
// stacks pre-faulted), and the resident size shows what mlockall pinned.
struct MemoryStatistics {
  // Minor faults of the RT thread itself (RUSAGE_THREAD) since its loop settled (after its first
  // ticks); -1 until the loop has settled.
  std::int64_t rt_thread_minor_faults_since_settle = -1;
  std::uint64_t process_minor_faults = 0;  // RUSAGE_SELF, since the process started
  std::uint64_t process_major_faults = 0;
  std::uint64_t rss_bytes = 0;     // VmRSS
  std::uint64_t locked_bytes = 0;  // VmLck (everything, once mlockall succeeded)
};

struct MpcStatistics {
  ShortText solver;  // "active-set", "ipopt"
  std::int64_t last_solve_ns = 0;
  ShortText last_status;  // "optimal", "deadline", "infeasible", ...
  std::uint64_t solves = 0;
  std::uint64_t fallbacks = 0;  // solves replaced by the shifted previous plan
};

struct BusCounters {
  ShortText interface;  // "can0", "inproc"
  ShortText state;      // "error-active", "error-warning", "error-passive", "bus-off"
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_queue_full = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t tx_retried = 0;         // frames sent a tick late after ENOBUFS, in order
  std::uint64_t tx_dropped = 0;         // frames dropped: the retry queue was full
  std::uint64_t recovery_attempts = 0;  // bus-off / down: recovery attempts so far
};

struct NodeStatus {
  bool present = false;  // false: not configured (e.g. buttons on GPIO, no I/O node)
  std::uint8_t node_id = 0;
  ShortText nmt_state;                 // "operational", "pre-operational", "stopped", "unknown"
  std::int64_t heartbeat_age_ns = -1;  // -1: no heartbeat seen yet
  ShortText cia402_state;  // drive only, e.g. "operation-enabled"; empty for other nodes
};

// The rope the controller was configured with and the one found from the swing
// (core::RtCycle's RopeLengthEstimator); estimated_m 0: no estimate yet (the swing was too small).
// filter_m: the rope the loop's Kalman filter runs with (the configured one until it is retuned).
struct RopeStatus {
  double configured_m = 0.0;
  double estimated_m = 0.0;
  double filter_m = 0.0;
};

// The hoist (the `hoist` section, core::HoistAxis): its axis state, the rope it measures (the
// travel controller's pendulum length while rope_valid), the rope speed it sends, the soft limit
// holding it back and its last fault. present false: no hoist section. Its node: nodes.hoist.
struct HoistStatus {
  bool present = false;
  ShortText state;  // "off", "enabling", "enabled", "stopping", "fault"
  bool rope_valid = false;
  double rope_length_m = 0.0;   // the last plausible measured length
  double rope_speed_mps = 0.0;  // > 0 pays out (lowers)
  double reference_mps = 0.0;
  ShortText limit;      // "none", "upper soft limit", "lower soft limit"
  LongText last_fault;  // "" until the first
};

// The last bring-up jog (`antiswayctl jog`, core::JogReport) and the configuration's signs it
// is judged against. id 0: no jog asked for since the daemon started.
struct JogStatus {
  std::uint32_t id = 0;
  ShortText phase;       // "moving", "settling", "done", "aborted", "refused"
  LongText reason;       // why it was refused or aborted, or how it ended
  ShortText drive_mode;  // "torque" (CST) or "velocity" (CSV)
  double speed_mps = 0.0, distance_m = 0.0, elapsed_s = 0.0;
  double travel_m = 0.0, mean_velocity_mps = 0.0;
  double initial_sway_rad = 0.0, expected_sway_rad = 0.0, sway_peak_rad = 0.0;
  double sway_correlation = 0.0;
  std::uint32_t theta_samples = 0;
  bool drive_disabled = false;                         // it ended with the drive's quick stop
  bool invert_direction = false, invert_sign = false;  // drive.scaling / inclinometer keys
};

struct DaemonStatus {
  static constexpr std::size_t kMaxFaults = 8;
  static constexpr int kJsonVersion = 1;

  ShortText supervisor_state;  // "start-up", "commissioning", "ready", "operating", ...
  LongText supervisor_reason;  // why the supervisor entered that state
  std::array<Fault, kMaxFaults> faults{};
  std::size_t fault_count = 0;  // active faults: faults[0 .. fault_count)
  LoopStatistics loop;
  MemoryStatistics memory;
  MpcStatistics mpc;
  BusCounters bus;
  NodeStatus drive;
  NodeStatus inclinometer;
  NodeStatus io;
  NodeStatus hoist_node;      // present with a hoist section
  LongText degraded;          // why the open-loop fallback drives; empty: not degraded
  LongText last_fault_reset;  // the answer to the last `antiswayctl fault-reset`
  ShortText scheme;           // "mpc-pid", "mpc", "zv-pid", "pid", "antisway"
  RopeStatus rope;
  HoistStatus hoist;
  JogStatus jog;
  double uptime_s = 0.0;

  // Appends a fault; returns false (and keeps the first kMaxFaults) when the list is full.
  bool add_fault(std::uint32_t code, std::string_view text) noexcept {
    if (fault_count >= kMaxFaults) return false;
    faults[fault_count].code = code;
    faults[fault_count].text.assign(text);
    ++fault_count;
    return true;
  }
};

static_assert(std::is_trivially_copyable_v<DaemonStatus>);

// One JSON object (with a trailing newline), keys as documented in daemon/ctl/status_json.cpp.
std::string to_json(const DaemonStatus& status);

// Parses what to_json() writes. Unknown keys are ignored (newer daemons may add some); a missing
// key, a wrong type or a version other than kJsonVersion throws std::runtime_error naming the key,
// but for "hoist" and "nodes.hoist", which a daemon from before the hoist does not send (no hoist).
DaemonStatus parse_status_json(std::string_view json);

// Human-readable multi-line text for the terminal (what `antiswayctl status` prints).
std::string to_text(const DaemonStatus& status);

}  // namespace antisway::ctl
