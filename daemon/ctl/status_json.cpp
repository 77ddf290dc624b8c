// JSON form of DaemonStatus (protocol version 1):
// {"version":1,"scheme":"mpc-pid","uptime_s":12.345,
//  "supervisor":{"state":"operating","reason":"..."},"degraded":"..." ("": not degraded),
//  "last_fault_reset":"...",
//  "faults":[{"code":33072,"text":"..."}],
//  "loop":{"ticks":N,"overruns":N,
//          "wakeup_latency_ns":{"p50":N,"p99":N,"p99_9":N,"max":N},"tick_compute_ns":{...}},
//  "memory":{"rt_thread_minor_faults_since_settle":N (-1: not settled yet),
//            "process_minor_faults":N,"process_major_faults":N,"rss_bytes":N,"locked_bytes":N},
//  "mpc":{"solver":"active-set","last_solve_ns":N,"last_status":"optimal","solves":N,"fallbacks":N},
//  "rope":{"configured_m":1.5,"estimated_m":1.832,"filter_m":1.832} (0: no estimate yet),
//  "bus":{"interface":"can0","state":"error-active","tx_frames":N,"rx_frames":N,
//         "tx_queue_full":N,"error_frames":N,"tx_retried":N,"tx_dropped":N,
//         "recovery_attempts":N},
//  "nodes":{"drive":{"present":true,"node_id":1,"nmt":"operational","heartbeat_age_ns":N,
//                    "cia402":"operation-enabled"},"inclinometer":{...},"io":{...}}}
#include <cinttypes>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "daemon/ctl/json_reader.hpp"
#include "daemon/ctl/status.hpp"

namespace antisway::ctl {
namespace {

void append_json_string(std::string& out, std::string_view text) {
  out += '"';
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

// Writes "key":value pairs with the commas between them.
class ObjectWriter {
 public:
  explicit ObjectWriter(std::string& out) : out_(out) { out_ += '{'; }
  ~ObjectWriter() { out_ += '}'; }
  ObjectWriter(const ObjectWriter&) = delete;
  ObjectWriter& operator=(const ObjectWriter&) = delete;

  std::string& key(std::string_view name) {
    if (!first_) out_ += ',';
    first_ = false;
    append_json_string(out_, name);
    out_ += ':';
    return out_;
  }
  void text(std::string_view name, std::string_view value) { append_json_string(key(name), value); }
  void u64(std::string_view name, std::uint64_t value) { key(name) += std::to_string(value); }
  void i64(std::string_view name, std::int64_t value) { key(name) += std::to_string(value); }
  void boolean(std::string_view name, bool value) { key(name) += value ? "true" : "false"; }
  void seconds(std::string_view name, double value) { millis(name, value); }
  void metres(std::string_view name, double value) { millis(name, value); }

 private:
  void millis(std::string_view name, double value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", value);
    key(name) += buf;
  }

  std::string& out_;
  bool first_ = true;
};

void write_percentiles(ObjectWriter& parent, std::string_view name, const LatencyPercentiles& p) {
  std::string& out = parent.key(name);
  ObjectWriter o(out);
  o.i64("p50", p.p50_ns);
  o.i64("p99", p.p99_ns);
  o.i64("p99_9", p.p99_9_ns);
  o.i64("max", p.max_ns);
}

void write_node(ObjectWriter& parent, std::string_view name, const NodeStatus& n) {
  ObjectWriter o(parent.key(name));
  o.boolean("present", n.present);
  o.u64("node_id", n.node_id);
  o.text("nmt", n.nmt_state.view());
  o.i64("heartbeat_age_ns", n.heartbeat_age_ns);
  o.text("cia402", n.cia402_state.view());
}

// Reading side.
template <std::size_t N>
void read_text(FixedText<N>& dst, const JsonValue& obj, std::string_view key,
               std::string_view path) {
  dst.assign(obj.at(key, path).as_string(std::string(path) + "." + std::string(key)));
}
std::string dotted(std::string_view path, std::string_view key) {
  return std::string(path) + "." + std::string(key);
}
std::uint64_t read_u64(const JsonValue& obj, std::string_view key, std::string_view path) {
  return obj.at(key, path).as_uint64(dotted(path, key));
}
std::int64_t read_i64(const JsonValue& obj, std::string_view key, std::string_view path) {
  return obj.at(key, path).as_int64(dotted(path, key));
}

LatencyPercentiles read_percentiles(const JsonValue& obj, std::string_view path) {
  LatencyPercentiles p;
  p.p50_ns = read_i64(obj, "p50", path);
  p.p99_ns = read_i64(obj, "p99", path);
  p.p99_9_ns = read_i64(obj, "p99_9", path);
  p.max_ns = read_i64(obj, "max", path);
  return p;
}

NodeStatus read_node(const JsonValue& obj, const std::string& path) {
  NodeStatus n;
  n.present = obj.at("present", path).as_bool(dotted(path, "present"));
  const std::uint64_t id = read_u64(obj, "node_id", path);
  if (id > 127) throw std::runtime_error("JSON: " + dotted(path, "node_id") + " must be 0..127");
  n.node_id = static_cast<std::uint8_t>(id);
  read_text(n.nmt_state, obj, "nmt", path);
  n.heartbeat_age_ns = read_i64(obj, "heartbeat_age_ns", path);
  read_text(n.cia402_state, obj, "cia402", path);
  return n;
}

}  // namespace

std::string to_json(const DaemonStatus& s) {
  std::string out;
  out.reserve(2048);
  {
    ObjectWriter root(out);
    root.i64("version", DaemonStatus::kJsonVersion);
    root.text("scheme", s.scheme.view());
    root.seconds("uptime_s", s.uptime_s);
    {
      ObjectWriter sup(root.key("supervisor"));
      sup.text("state", s.supervisor_state.view());
      sup.text("reason", s.supervisor_reason.view());
    }
    root.text("degraded", s.degraded.view());
    root.text("last_fault_reset", s.last_fault_reset.view());
    {
      std::string& faults = root.key("faults");
      faults += '[';
      const std::size_t n =
          s.fault_count < DaemonStatus::kMaxFaults ? s.fault_count : DaemonStatus::kMaxFaults;
      for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) faults += ',';
        ObjectWriter f(faults);
        f.u64("code", s.faults[i].code);
        f.text("text", s.faults[i].text.view());
      }
      faults += ']';
    }
    {
      ObjectWriter loop(root.key("loop"));
      loop.u64("ticks", s.loop.ticks);
      loop.u64("overruns", s.loop.overruns);
      write_percentiles(loop, "wakeup_latency_ns", s.loop.wakeup_latency);
      write_percentiles(loop, "tick_compute_ns", s.loop.tick_compute);
    }
    {
      ObjectWriter memory(root.key("memory"));
      memory.i64("rt_thread_minor_faults_since_settle",
                 s.memory.rt_thread_minor_faults_since_settle);
      memory.u64("process_minor_faults", s.memory.process_minor_faults);
      memory.u64("process_major_faults", s.memory.process_major_faults);
      memory.u64("rss_bytes", s.memory.rss_bytes);
      memory.u64("locked_bytes", s.memory.locked_bytes);
    }
    {
      ObjectWriter mpc(root.key("mpc"));
      mpc.text("solver", s.mpc.solver.view());
      mpc.i64("last_solve_ns", s.mpc.last_solve_ns);
      mpc.text("last_status", s.mpc.last_status.view());
      mpc.u64("solves", s.mpc.solves);
      mpc.u64("fallbacks", s.mpc.fallbacks);
    }
    {
      ObjectWriter rope(root.key("rope"));
      rope.metres("configured_m", s.rope.configured_m);
      rope.metres("estimated_m", s.rope.estimated_m);
      rope.metres("filter_m", s.rope.filter_m);
    }
    {
      ObjectWriter bus(root.key("bus"));
      bus.text("interface", s.bus.interface.view());
      bus.text("state", s.bus.state.view());
      bus.u64("tx_frames", s.bus.tx_frames);
      bus.u64("rx_frames", s.bus.rx_frames);
      bus.u64("tx_queue_full", s.bus.tx_queue_full);
      bus.u64("error_frames", s.bus.error_frames);
      bus.u64("tx_retried", s.bus.tx_retried);
      bus.u64("tx_dropped", s.bus.tx_dropped);
      bus.u64("recovery_attempts", s.bus.recovery_attempts);
    }
    {
      ObjectWriter nodes(root.key("nodes"));
      write_node(nodes, "drive", s.drive);
      write_node(nodes, "inclinometer", s.inclinometer);
      write_node(nodes, "io", s.io);
    }
  }
  out += '\n';
  return out;
}

DaemonStatus parse_status_json(std::string_view json) {
  const JsonValue root = JsonValue::parse(json);
  const std::int64_t version = root.at("version", "").as_int64("version");
  if (version != DaemonStatus::kJsonVersion) {
    throw std::runtime_error("status JSON version " + std::to_string(version) +
                             " is not supported (this client reads version " +
                             std::to_string(DaemonStatus::kJsonVersion) + ")");
  }
  DaemonStatus s;
  s.scheme.assign(root.at("scheme", "").as_string("scheme"));
  s.uptime_s = root.at("uptime_s", "").as_double("uptime_s");

  const JsonValue& sup = root.at("supervisor", "");
  read_text(s.supervisor_state, sup, "state", "supervisor");
  read_text(s.supervisor_reason, sup, "reason", "supervisor");
  s.degraded.assign(root.at("degraded", "").as_string("degraded"));
  s.last_fault_reset.assign(root.at("last_fault_reset", "").as_string("last_fault_reset"));

  for (const JsonValue& f : root.at("faults", "").as_array("faults")) {
    const std::uint64_t code = read_u64(f, "code", "faults[]");
    if (code > UINT32_MAX) throw std::runtime_error("JSON: faults[].code out of range");
    s.add_fault(static_cast<std::uint32_t>(code),
                f.at("text", "faults[]").as_string("faults[].text"));
  }

  const JsonValue& loop = root.at("loop", "");
  s.loop.ticks = read_u64(loop, "ticks", "loop");
  s.loop.overruns = read_u64(loop, "overruns", "loop");
  s.loop.wakeup_latency =
      read_percentiles(loop.at("wakeup_latency_ns", "loop"), "loop.wakeup_latency_ns");
  s.loop.tick_compute =
      read_percentiles(loop.at("tick_compute_ns", "loop"), "loop.tick_compute_ns");

  const JsonValue& memory = root.at("memory", "");
  s.memory.rt_thread_minor_faults_since_settle =
      read_i64(memory, "rt_thread_minor_faults_since_settle", "memory");
  s.memory.process_minor_faults = read_u64(memory, "process_minor_faults", "memory");
  s.memory.process_major_faults = read_u64(memory, "process_major_faults", "memory");
  s.memory.rss_bytes = read_u64(memory, "rss_bytes", "memory");
  s.memory.locked_bytes = read_u64(memory, "locked_bytes", "memory");

  const JsonValue& mpc = root.at("mpc", "");
  read_text(s.mpc.solver, mpc, "solver", "mpc");
  s.mpc.last_solve_ns = read_i64(mpc, "last_solve_ns", "mpc");
  read_text(s.mpc.last_status, mpc, "last_status", "mpc");
  s.mpc.solves = read_u64(mpc, "solves", "mpc");
  s.mpc.fallbacks = read_u64(mpc, "fallbacks", "mpc");

  const JsonValue& rope = root.at("rope", "");
  s.rope.configured_m = rope.at("configured_m", "rope").as_double("rope.configured_m");
  s.rope.estimated_m = rope.at("estimated_m", "rope").as_double("rope.estimated_m");
  s.rope.filter_m = rope.at("filter_m", "rope").as_double("rope.filter_m");

  const JsonValue& bus = root.at("bus", "");
  read_text(s.bus.interface, bus, "interface", "bus");
  read_text(s.bus.state, bus, "state", "bus");
  s.bus.tx_frames = read_u64(bus, "tx_frames", "bus");
  s.bus.rx_frames = read_u64(bus, "rx_frames", "bus");
  s.bus.tx_queue_full = read_u64(bus, "tx_queue_full", "bus");
  s.bus.error_frames = read_u64(bus, "error_frames", "bus");
  s.bus.tx_retried = read_u64(bus, "tx_retried", "bus");
  s.bus.tx_dropped = read_u64(bus, "tx_dropped", "bus");
  s.bus.recovery_attempts = read_u64(bus, "recovery_attempts", "bus");

  const JsonValue& nodes = root.at("nodes", "");
  s.drive = read_node(nodes.at("drive", "nodes"), "nodes.drive");
  s.inclinometer = read_node(nodes.at("inclinometer", "nodes"), "nodes.inclinometer");
  s.io = read_node(nodes.at("io", "nodes"), "nodes.io");
  return s;
}

}  // namespace antisway::ctl
