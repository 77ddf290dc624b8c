// JSON form of DaemonStatus (protocol version 1), written and read with nlohmann-json:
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
//  "hoist":{"present":true,"state":"enabled","rope_valid":true,"rope_length_m":2.5,
//           "rope_speed_mps":0.0,"reference_mps":0.0,"limit":"none","last_fault":""},
//  "bus":{"interface":"can0","state":"error-active","tx_frames":N,"rx_frames":N,
//         "tx_queue_full":N,"error_frames":N,"tx_retried":N,"tx_dropped":N,
//         "recovery_attempts":N},
//  "jog":{"id":N (0: none yet),"phase":"done","reason":"...","drive_mode":"torque",
//         "speed_mps":0.05,"distance_m":0.05,"elapsed_s":..,"travel_m":..,"mean_velocity_mps":..,
//         "initial_sway_rad":..,"expected_sway_rad":..,"sway_peak_rad":..,"sway_correlation":..,
//         "theta_samples":N,"drive_disabled":false,"invert_direction":false,"invert_sign":false}
//         (its numbers at full precision: the sway is a fraction of a degree),
//  "nodes":{"drive":{"present":true,"node_id":1,"nmt":"operational","heartbeat_age_ns":N,
//                    "cia402":"operation-enabled"},"inclinometer":{...},"io":{...},
//           "hoist":{...}}}
// Seconds and metres keep three decimals (milliseconds, millimetres).
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "daemon/ctl/status.hpp"

namespace antisway::ctl {
namespace {

// Keys in the order documented above (nlohmann::json would sort them).
using Json = nlohmann::ordered_json;

double thousandths(double value) { return std::round(value * 1000.0) / 1000.0; }

std::string text(std::string_view view) { return std::string(view); }

Json percentiles_json(const LatencyPercentiles& p) {
  return {{"p50", p.p50_ns}, {"p99", p.p99_ns}, {"p99_9", p.p99_9_ns}, {"max", p.max_ns}};
}

Json node_json(const NodeStatus& n) {
  return {{"present", n.present},
          {"node_id", n.node_id},
          {"nmt", text(n.nmt_state.view())},
          {"heartbeat_age_ns", n.heartbeat_age_ns},
          {"cia402", text(n.cia402_state.view())}};
}

Json faults_json(const DaemonStatus& s) {
  Json faults = Json::array();
  const std::size_t n =
      s.fault_count < DaemonStatus::kMaxFaults ? s.fault_count : DaemonStatus::kMaxFaults;
  for (std::size_t i = 0; i < n; ++i) {
    faults.push_back({{"code", s.faults[i].code}, {"text", text(s.faults[i].text.view())}});
  }
  return faults;
}

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("status JSON: " + what);
}

// One JSON object being read, with its path for the error messages ("nodes.drive"): every
// accessor throws naming path.key when the key is missing or its value has the wrong type.
class ObjectReader {
 public:
  ObjectReader(const Json& value, std::string path) : value_(value), path_(std::move(path)) {
    if (!value_.is_object()) {
      fail((path_.empty() ? std::string("the status") : path_) + " should be an object, is " +
           value_.type_name());
    }
  }

  ObjectReader object(std::string_view key) const { return {member(key), name(key)}; }
  bool has(std::string_view key) const { return value_.find(key) != value_.end(); }
  const Json& array(std::string_view key) const { return typed(key, &Json::is_array, "an array"); }
  const std::string& string(std::string_view key) const {
    return typed(key, &Json::is_string, "a string").get_ref<const std::string&>();
  }
  bool boolean(std::string_view key) const {
    return typed(key, &Json::is_boolean, "a boolean").get<bool>();
  }
  double number(std::string_view key) const {
    return typed(key, &Json::is_number, "a number").get<double>();
  }
  std::uint64_t u64(std::string_view key) const {
    return typed(key, &Json::is_number_unsigned, "a non-negative integer").get<std::uint64_t>();
  }
  // Below 2^63: nlohmann keeps non-negative literals as unsigned.
  std::int64_t i64(std::string_view key) const {
    const Json& v = typed(key, &Json::is_number_integer, "an integer");
    if (v.is_number_unsigned() &&
        v.get<std::uint64_t>() >
            static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail(name(key) + " is out of the 64-bit signed range: " + v.dump());
    }
    return v.get<std::int64_t>();
  }
  std::uint64_t u64_at_most(std::string_view key, std::uint64_t max) const {
    const std::uint64_t v = u64(key);
    if (v > max)
      fail(name(key) + " must be 0.." + std::to_string(max) + ", is " + std::to_string(v));
    return v;
  }
  template <std::size_t N>
  void read(FixedText<N>& dst, std::string_view key) const {
    dst.assign(string(key));
  }

 private:
  std::string name(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }
  const Json& member(std::string_view key) const {
    const auto it = value_.find(key);
    if (it == value_.end()) fail("missing key " + name(key));
    return *it;
  }
  const Json& typed(std::string_view key, bool (Json::*is)() const noexcept,
                    const char* expected) const {
    const Json& v = member(key);
    if (!(v.*is)()) fail(name(key) + " should be " + expected + ", is " + v.dump());
    return v;
  }

  const Json& value_;
  std::string path_;
};

LatencyPercentiles read_percentiles(const ObjectReader& o) {
  return {o.i64("p50"), o.i64("p99"), o.i64("p99_9"), o.i64("max")};
}

NodeStatus read_node(const ObjectReader& o) {
  NodeStatus n;
  n.present = o.boolean("present");
  n.node_id = static_cast<std::uint8_t>(o.u64_at_most("node_id", 127));
  o.read(n.nmt_state, "nmt");
  n.heartbeat_age_ns = o.i64("heartbeat_age_ns");
  o.read(n.cia402_state, "cia402");
  return n;
}

}  // namespace

std::string to_json(const DaemonStatus& s) {
  const Json root = {
      {"version", DaemonStatus::kJsonVersion},
      {"scheme", text(s.scheme.view())},
      {"uptime_s", thousandths(s.uptime_s)},
      {"supervisor",
       {{"state", text(s.supervisor_state.view())}, {"reason", text(s.supervisor_reason.view())}}},
      {"degraded", text(s.degraded.view())},
      {"last_fault_reset", text(s.last_fault_reset.view())},
      {"faults", faults_json(s)},
      {"loop",
       {{"ticks", s.loop.ticks},
        {"overruns", s.loop.overruns},
        {"wakeup_latency_ns", percentiles_json(s.loop.wakeup_latency)},
        {"tick_compute_ns", percentiles_json(s.loop.tick_compute)}}},
      {"memory",
       {{"rt_thread_minor_faults_since_settle", s.memory.rt_thread_minor_faults_since_settle},
        {"process_minor_faults", s.memory.process_minor_faults},
        {"process_major_faults", s.memory.process_major_faults},
        {"rss_bytes", s.memory.rss_bytes},
        {"locked_bytes", s.memory.locked_bytes}}},
      {"mpc",
       {{"solver", text(s.mpc.solver.view())},
        {"last_solve_ns", s.mpc.last_solve_ns},
        {"last_status", text(s.mpc.last_status.view())},
        {"solves", s.mpc.solves},
        {"fallbacks", s.mpc.fallbacks}}},
      {"rope",
       {{"configured_m", thousandths(s.rope.configured_m)},
        {"estimated_m", thousandths(s.rope.estimated_m)},
        {"filter_m", thousandths(s.rope.filter_m)}}},
      {"hoist",
       {{"present", s.hoist.present},
        {"state", text(s.hoist.state.view())},
        {"rope_valid", s.hoist.rope_valid},
        {"rope_length_m", thousandths(s.hoist.rope_length_m)},
        {"rope_speed_mps", thousandths(s.hoist.rope_speed_mps)},
        {"reference_mps", thousandths(s.hoist.reference_mps)},
        {"limit", text(s.hoist.limit.view())},
        {"last_fault", text(s.hoist.last_fault.view())}}},
      {"jog",
       {{"id", s.jog.id},
        {"phase", text(s.jog.phase.view())},
        {"reason", text(s.jog.reason.view())},
        {"drive_mode", text(s.jog.drive_mode.view())},
        {"speed_mps", s.jog.speed_mps},
        {"distance_m", s.jog.distance_m},
        {"elapsed_s", s.jog.elapsed_s},
        {"travel_m", s.jog.travel_m},
        {"mean_velocity_mps", s.jog.mean_velocity_mps},
        {"initial_sway_rad", s.jog.initial_sway_rad},
        {"expected_sway_rad", s.jog.expected_sway_rad},
        {"sway_peak_rad", s.jog.sway_peak_rad},
        {"sway_correlation", s.jog.sway_correlation},
        {"theta_samples", s.jog.theta_samples},
        {"drive_disabled", s.jog.drive_disabled},
        {"invert_direction", s.jog.invert_direction},
        {"invert_sign", s.jog.invert_sign}}},
      {"bus",
       {{"interface", text(s.bus.interface.view())},
        {"state", text(s.bus.state.view())},
        {"tx_frames", s.bus.tx_frames},
        {"rx_frames", s.bus.rx_frames},
        {"tx_queue_full", s.bus.tx_queue_full},
        {"error_frames", s.bus.error_frames},
        {"tx_retried", s.bus.tx_retried},
        {"tx_dropped", s.bus.tx_dropped},
        {"recovery_attempts", s.bus.recovery_attempts}}},
      {"nodes",
       {{"drive", node_json(s.drive)},
        {"inclinometer", node_json(s.inclinometer)},
        {"io", node_json(s.io)},
        {"hoist", node_json(s.hoist_node)}}}};
  // A status must always render: bytes that are not UTF-8 become U+FFFD instead of throwing.
  return root.dump(-1, ' ', false, Json::error_handler_t::replace) + "\n";
}

DaemonStatus parse_status_json(std::string_view json) {
  Json document;
  try {
    document = Json::parse(json);
  } catch (const Json::parse_error& e) {
    fail(e.what());
  }
  const ObjectReader root(document, "");
  const std::int64_t version = root.i64("version");
  if (version != DaemonStatus::kJsonVersion) {
    throw std::runtime_error("status JSON version " + std::to_string(version) +
                             " is not supported (this client reads version " +
                             std::to_string(DaemonStatus::kJsonVersion) + ")");
  }
  DaemonStatus s;
  root.read(s.scheme, "scheme");
  s.uptime_s = root.number("uptime_s");

  const ObjectReader sup = root.object("supervisor");
  sup.read(s.supervisor_state, "state");
  sup.read(s.supervisor_reason, "reason");
  root.read(s.degraded, "degraded");
  root.read(s.last_fault_reset, "last_fault_reset");

  const Json& faults = root.array("faults");
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const ObjectReader f(faults[i], "faults[" + std::to_string(i) + "]");
    s.add_fault(static_cast<std::uint32_t>(f.u64_at_most("code", UINT32_MAX)), f.string("text"));
  }

  const ObjectReader loop = root.object("loop");
  s.loop.ticks = loop.u64("ticks");
  s.loop.overruns = loop.u64("overruns");
  s.loop.wakeup_latency = read_percentiles(loop.object("wakeup_latency_ns"));
  s.loop.tick_compute = read_percentiles(loop.object("tick_compute_ns"));

  const ObjectReader memory = root.object("memory");
  s.memory.rt_thread_minor_faults_since_settle = memory.i64("rt_thread_minor_faults_since_settle");
  s.memory.process_minor_faults = memory.u64("process_minor_faults");
  s.memory.process_major_faults = memory.u64("process_major_faults");
  s.memory.rss_bytes = memory.u64("rss_bytes");
  s.memory.locked_bytes = memory.u64("locked_bytes");

  const ObjectReader mpc = root.object("mpc");
  mpc.read(s.mpc.solver, "solver");
  s.mpc.last_solve_ns = mpc.i64("last_solve_ns");
  mpc.read(s.mpc.last_status, "last_status");
  s.mpc.solves = mpc.u64("solves");
  s.mpc.fallbacks = mpc.u64("fallbacks");

  const ObjectReader rope = root.object("rope");
  s.rope.configured_m = rope.number("configured_m");
  s.rope.estimated_m = rope.number("estimated_m");
  s.rope.filter_m = rope.number("filter_m");

  // A daemon from before the hoist sends neither "hoist" nor "nodes.hoist": no hoist then.
  if (root.has("hoist")) {
    const ObjectReader hoist = root.object("hoist");
    s.hoist.present = hoist.boolean("present");
    hoist.read(s.hoist.state, "state");
    s.hoist.rope_valid = hoist.boolean("rope_valid");
    s.hoist.rope_length_m = hoist.number("rope_length_m");
    s.hoist.rope_speed_mps = hoist.number("rope_speed_mps");
    s.hoist.reference_mps = hoist.number("reference_mps");
    hoist.read(s.hoist.limit, "limit");
    hoist.read(s.hoist.last_fault, "last_fault");
  }

  const ObjectReader jog = root.object("jog");
  s.jog.id = static_cast<std::uint32_t>(jog.u64_at_most("id", UINT32_MAX));
  jog.read(s.jog.phase, "phase");
  jog.read(s.jog.reason, "reason");
  jog.read(s.jog.drive_mode, "drive_mode");
  s.jog.speed_mps = jog.number("speed_mps");
  s.jog.distance_m = jog.number("distance_m");
  s.jog.elapsed_s = jog.number("elapsed_s");
  s.jog.travel_m = jog.number("travel_m");
  s.jog.mean_velocity_mps = jog.number("mean_velocity_mps");
  s.jog.initial_sway_rad = jog.number("initial_sway_rad");
  s.jog.expected_sway_rad = jog.number("expected_sway_rad");
  s.jog.sway_peak_rad = jog.number("sway_peak_rad");
  s.jog.sway_correlation = jog.number("sway_correlation");
  s.jog.theta_samples = static_cast<std::uint32_t>(jog.u64_at_most("theta_samples", UINT32_MAX));
  s.jog.drive_disabled = jog.boolean("drive_disabled");
  s.jog.invert_direction = jog.boolean("invert_direction");
  s.jog.invert_sign = jog.boolean("invert_sign");

  const ObjectReader bus = root.object("bus");
  bus.read(s.bus.interface, "interface");
  bus.read(s.bus.state, "state");
  s.bus.tx_frames = bus.u64("tx_frames");
  s.bus.rx_frames = bus.u64("rx_frames");
  s.bus.tx_queue_full = bus.u64("tx_queue_full");
  s.bus.error_frames = bus.u64("error_frames");
  s.bus.tx_retried = bus.u64("tx_retried");
  s.bus.tx_dropped = bus.u64("tx_dropped");
  s.bus.recovery_attempts = bus.u64("recovery_attempts");

  const ObjectReader nodes = root.object("nodes");
  s.drive = read_node(nodes.object("drive"));
  s.inclinometer = read_node(nodes.object("inclinometer"));
  s.io = read_node(nodes.object("io"));
  if (nodes.has("hoist")) s.hoist_node = read_node(nodes.object("hoist"));
  return s;
}

}  // namespace antisway::ctl
