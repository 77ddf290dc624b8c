#include "daemon/config/can_config.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "daemon/config/can_bus_load.hpp"

namespace antisway::config {

namespace co = drivers::canopen;

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr const char* kFromDevice = "from_device";

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%X", static_cast<unsigned>(v));
  return buf;
}

// Decimal or 0x-prefixed hexadecimal, the whole text, no sign; nullopt otherwise.
std::optional<std::uint64_t> parse_unsigned(const std::string& text) {
  const bool is_hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const char* first = text.data() + (is_hex ? 2 : 0);
  const char* last = text.data() + text.size();
  if (first == last) return std::nullopt;
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(first, last, v, is_hex ? 16 : 10);
  if (ec != std::errc() || end != last) return std::nullopt;
  return v;
}

// Section has no reader for 32-bit unsigned values (identity) or hex: text, then parse here.
bool read_unsigned(Section& s, const std::string& key, std::uint32_t& value, std::uint32_t min,
                   std::uint32_t max, bool show_hex) {
  std::string text;
  if (!s.text(key, text)) return false;
  const std::optional<std::uint64_t> v = parse_unsigned(text);
  if (!v) {
    s.error(key, "expected an unsigned integer (decimal or 0x... hex), found '" + text + "'");
    return false;
  }
  if (*v < min || *v > max) {
    const auto show = [&](std::uint32_t x) { return show_hex ? hex(x) : std::to_string(x); };
    s.error(key, "value " + text + " is out of range: must be in [" + show(min) + ", " + show(max) +
                     "]");
    return false;
  }
  value = static_cast<std::uint32_t>(*v);
  return true;
}

bool read_u16(Section& s, const std::string& key, std::uint16_t& value) {
  int v = value;
  if (!s.integer(key, v, Range::closed(0, 0xFFFF))) return false;
  value = static_cast<std::uint16_t>(v);
  return true;
}

bool read_unsigned_int(Section& s, const std::string& key, unsigned& value, int min, int max) {
  int v = static_cast<int>(value);
  if (!s.integer(key, v, Range::closed(min, max))) return false;
  value = static_cast<unsigned>(v);
  return true;
}

// A PDO COB-ID: an 11-bit identifier outside CiA 301's restricted ones. When the key is absent
// and the id was the predefined one of the old node id, it follows a changed node id.
void read_pdo_cob_id(Section& s, const std::string& key, std::uint32_t& id,
                     std::uint32_t predefined_old, std::uint32_t predefined_new) {
  if (!s.has(key)) {
    if (id == predefined_old) id = predefined_new;
    return;
  }
  std::uint32_t v = id;
  if (!read_unsigned(s, key, v, 1, 0x7FF, true)) return;
  if (is_restricted_can_id(v)) {
    s.error(key, hex(v) + " is a CAN-ID that CiA 301 restricts (NMT, SDO, heartbeat or reserved)");
    return;
  }
  id = v;
}

void read_identity(Section& parent, std::optional<drivers::IdentityCheck>& identity) {
  if (!parent.has("identity")) return;
  Section s = parent.child("identity");
  drivers::IdentityCheck id;
  if (!s.has("vendor_id")) s.error("vendor_id", "required key is missing (0x1018:01)");
  if (!s.has("product_code")) s.error("product_code", "required key is missing (0x1018:02)");
  read_unsigned(s, "vendor_id", id.vendor_id, 0, 0xFFFFFFFFu, true);
  read_unsigned(s, "product_code", id.product_code, 0, 0xFFFFFFFFu, true);
  std::uint32_t revision = 0;
  if (read_unsigned(s, "revision", revision, 0, 0xFFFFFFFFu, true)) id.revision = revision;
  s.finish();
  identity = id;
}

// node_id, identity and the heartbeat times of a device section. Returns the node id before.
co::NodeId read_node(Section& s, CanNodeConfig& n) {
  const co::NodeId before = n.node_id;
  int id = n.node_id;
  if (s.integer("node_id", id, Range::closed(co::kMinNodeId, co::kMaxNodeId))) {
    n.node_id = static_cast<co::NodeId>(id);
  }
  read_identity(s, n.identity);
  read_u16(s, "heartbeat_producer_ms", n.heartbeat_producer_ms);
  read_u16(s, "heartbeat_timeout_ms", n.heartbeat_timeout_ms);
  read_u16(s, "master_heartbeat_timeout_ms", n.master_heartbeat_timeout_ms);
  if (n.heartbeat_timeout_ms != 0 && n.heartbeat_timeout_ms <= n.heartbeat_producer_ms) {
    s.error("heartbeat_timeout_ms",
            "the master's consumer time " + std::to_string(n.heartbeat_timeout_ms) +
                " ms must exceed the node's producer time heartbeat_producer_ms = " +
                std::to_string(n.heartbeat_producer_ms) + " ms");
  }
  if (n.heartbeat_timeout_ms != 0 && n.heartbeat_producer_ms == 0) {
    s.error("heartbeat_timeout_ms",
            "the node sends no heartbeat (heartbeat_producer_ms = 0): set 0 to not watch it");
  }
  return before;
}

void read_can(Section& s, CanConfig& c) {
  if (s.text("interface", c.interface)) {
    // Linux interface names: IFNAMSIZ is 16 with the terminating NUL.
    if (c.interface.empty() || c.interface.size() > 15 ||
        c.interface.find_first_of("/ \t") != std::string::npos) {
      s.error("interface", "'" + c.interface +
                               "' is not a network interface name (1..15 characters, no '/' "
                               "or spaces)");
    }
  }
  s.number("bitrate_bps", c.bitrate_bps, {0.0, 1'000'000.0, true, false});
  s.number("sync_period_s", c.sync_period_s, {0.0, 1.0, true, false});
  int master = c.master_node_id;
  if (s.integer("master_node_id", master, Range::closed(co::kMinNodeId, co::kMaxNodeId))) {
    c.master_node_id = static_cast<co::NodeId>(master);
  }
  read_u16(s, "master_heartbeat_ms", c.master_heartbeat_ms);
  s.number("sdo_timeout_s", c.sdo_timeout_s, {0.0, 10.0, true, false});
}

// A number, or the word from_device (the value is read by SDO at commissioning).
bool read_number_or_device(Section& s, const std::string& key, double& value, bool& from_device,
                           Range range) {
  if (!s.has(key)) return false;
  std::string text;
  if (!s.text(key, text)) return false;
  if (text == kFromDevice) {
    from_device = true;
    return true;
  }
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    s.error(key, "expected a number or " + std::string(kFromDevice) + ", found '" + text + "'");
    return false;
  }
  if (!range.contains(v)) {
    s.error(key, "value " + text + " is out of range: must be " + range.describe());
    return false;
  }
  value = v;
  from_device = false;
  return true;
}

void read_scaling(Section s, DriveCanConfig& d) {
  drivers::DriveScalingConfig& sc = d.scaling;
  const bool per_metre = s.has("counts_per_metre");
  const bool per_rev = s.has("counts_per_motor_revolution");
  s.number("counts_per_metre", sc.counts_per_metre, Range::positive());
  s.number("counts_per_motor_revolution", sc.counts_per_motor_revolution, Range::positive());
  s.number("gear_ratio", sc.gear_ratio, Range::positive());
  s.number("wheel_radius_m", sc.wheel_radius_m, Range::positive());
  s.number("velocity_unit_counts_per_s", sc.velocity_unit_counts_per_s, Range::positive());
  s.number("gear_efficiency", sc.gear_efficiency, {0.0, 1.0, true, false});
  s.boolean("invert_direction", sc.invert_direction);
  read_number_or_device(s, "rated_torque_mnm", sc.rated_torque_mnm, d.rated_torque_from_device,
                        {0.0, 4294967295.0, true, false});
  if (per_metre && per_rev) {
    s.error("counts_per_metre",
            "give the position scale one way only: counts_per_metre, or "
            "counts_per_motor_revolution with gear_ratio and wheel_radius_m");
  } else if (per_metre) {
    sc.counts_per_motor_revolution = 0.0;
  } else if (per_rev) {
    sc.counts_per_metre = 0.0;
  }
  // What the driver will check, with a stand-in for a rated torque still to be read.
  drivers::DriveScalingConfig probe = sc;
  if (d.rated_torque_from_device) probe.rated_torque_mnm = 1.0;
  try {
    const drivers::DriveScaling check(probe);
    (void)check;
  } catch (const std::invalid_argument& e) {
    s.log().add(s.node(), s.path(), e.what());
  }
  s.finish();
}

void read_drive(Section& s, DriveCanConfig& d) {
  const co::NodeId before = read_node(s, d.node);
  const co::NodeId after = d.node.node_id;
  int mode = d.mode == drivers::cia402::Mode::kCyclicSynchronousVelocity ? 1 : 0;
  if (s.choice("mode", {"torque", "velocity"}, mode)) {
    d.mode = mode == 1 ? drivers::cia402::Mode::kCyclicSynchronousVelocity
                       : drivers::cia402::Mode::kCyclicSynchronousTorque;
  }
  s.boolean("clear_halt_before_mode_change", d.clear_halt_before_mode_change);
  s.boolean("write_cycle_period", d.write_cycle_period);
  read_pdo_cob_id(s, "tpdo1_cob_id", d.tpdo1_cob_id, co::tpdo_cob_id(1, before),
                  co::tpdo_cob_id(1, after));
  read_pdo_cob_id(s, "tpdo2_cob_id", d.tpdo2_cob_id, co::tpdo_cob_id(2, before),
                  co::tpdo_cob_id(2, after));
  read_pdo_cob_id(s, "rpdo1_cob_id", d.rpdo1_cob_id, co::rpdo_cob_id(1, before),
                  co::rpdo_cob_id(1, after));
  d.rpdo1_deadline_given = read_u16(s, "rpdo1_deadline_ms", d.rpdo1_deadline_ms);
  double v = 0.0;
  if (s.number("max_profile_velocity_mps", v, {0.0, 100.0, true, false})) {
    d.max_profile_velocity_mps = v;
    d.max_profile_velocity_given = true;
  }
  if (s.number("max_motor_speed_mps", v, {0.0, 100.0, true, false})) {
    d.max_motor_speed_mps = v;
    d.max_motor_speed_given = true;
  }
  std::uint16_t permille = 0;
  if (read_u16(s, "max_torque_permille", permille)) {
    if (permille == 0) {
      s.error("max_torque_permille",
              "0 would leave the drive no torque (1..65535 per mille of "
              "the rated torque 0x6076)");
    } else {
      d.max_torque_permille = permille;
    }
  }
  read_scaling(s.child("scaling"), d);
}

void read_drum(Section s, drivers::HoistDrumConfig& d) {
  const bool per_metre = s.has("increments_per_metre");
  const bool per_rev = s.has("increments_per_motor_revolution");
  s.number("increments_per_metre", d.increments_per_metre, Range::positive());
  s.number("increments_per_motor_revolution", d.increments_per_motor_revolution, Range::positive());
  s.number("gear_ratio", d.gear_ratio, Range::positive());
  s.number("drum_diameter_m", d.drum_diameter_m, {0.0, 10.0, true, false});
  s.integer("reeving", d.reeving, Range::closed(1, 16));
  s.number("velocity_unit_increments_per_s", d.velocity_unit_increments_per_s, Range::positive());
  s.number("rated_torque_mnm", d.rated_torque_mnm, {0.0, 4294967295.0, true, false});
  s.number("gear_efficiency", d.gear_efficiency, {0.0, 1.0, true, false});
  s.boolean("invert_direction", d.invert_direction);
  s.number("rope_length_at_reference_m", d.rope_length_at_reference_m, {0.0, 200.0, true, false});
  int reference = d.reference_position_increments;
  if (s.integer("reference_position_increments", reference)) {
    d.reference_position_increments = reference;
  }
  if (per_metre && per_rev) {
    s.error("increments_per_metre",
            "give the rope scale one way only: increments_per_metre, or "
            "increments_per_motor_revolution with gear_ratio, drum_diameter_m and reeving");
  } else if (per_metre) {
    d.increments_per_motor_revolution = 0.0;
  } else if (per_rev) {
    d.increments_per_metre = 0.0;
  }
  try {
    const drivers::HoistDrum check(d);
    (void)check;
  } catch (const std::invalid_argument& e) {
    s.log().add(s.node(), s.path(), e.what());
  }
  s.finish();
}

void read_hoist(Section& s, HoistCanConfig& h) {
  const co::NodeId before = read_node(s, h.node);
  const co::NodeId after = h.node.node_id;
  read_pdo_cob_id(s, "tpdo1_cob_id", h.tpdo1_cob_id, co::tpdo_cob_id(1, before),
                  co::tpdo_cob_id(1, after));
  read_pdo_cob_id(s, "tpdo2_cob_id", h.tpdo2_cob_id, co::tpdo_cob_id(2, before),
                  co::tpdo_cob_id(2, after));
  read_pdo_cob_id(s, "rpdo1_cob_id", h.rpdo1_cob_id, co::rpdo_cob_id(1, before),
                  co::rpdo_cob_id(1, after));
  s.number("rope_length_min_m", h.rope_length_min_m, {0.0, 200.0, true, false});
  s.number("rope_length_max_m", h.rope_length_max_m, {0.0, 200.0, true, false});
  s.number("speed_max_mps", h.speed_max_mps, {0.0, 10.0, true, false});
  s.number("acceleration_max_mps2", h.acceleration_max_mps2, {0.0, 10.0, true, false});
  read_unsigned_int(s, "up_bit", h.up_bit, 0, 7);
  read_unsigned_int(s, "down_bit", h.down_bit, 0, 7);
  if (h.rope_length_min_m >= h.rope_length_max_m) {
    s.error("rope_length_max_m",
            "must exceed rope_length_min_m = " + std::to_string(h.rope_length_min_m) + " m");
  }
  if (h.up_bit == h.down_bit) {
    s.error("down_bit", "up_bit and down_bit are both " + std::to_string(h.up_bit) +
                            ": each button needs its own input");
  }
  read_drum(s.child("drum"), h.drum);
}

// The hoist's buttons share the I/O module's input byte with the travel buttons.
void check_hoist_bits(Section& hoist, const HoistCanConfig& h, const ButtonsConfig& b) {
  if (b.source != ButtonSource::kCan) return;
  for (const auto& [key, bit] :
       {std::pair{"up_bit", h.up_bit}, std::pair{"down_bit", h.down_bit}}) {
    if (bit == b.forward_bit || bit == b.backward_bit) {
      hoist.error(key, std::string(key) + " " + std::to_string(bit) +
                           " is already a travel button (buttons.can.forward_bit / "
                           "backward_bit): each button needs its own input");
    }
  }
}

// RPDO1 comes every SYNC: a deadline within two periods trips on one late frame.
void check_rpdo_deadline(Section& s, const DriveCanConfig& d, double sync_period_s) {
  if (d.rpdo1_deadline_ms == 0) return;
  const double period_ms = sync_period_s * 1e3;
  if (d.rpdo1_deadline_ms <= 2.0 * period_ms) {
    s.error("rpdo1_deadline_ms", std::to_string(d.rpdo1_deadline_ms) +
                                     " ms is not above two SYNC periods (can.sync_period_s = " +
                                     std::to_string(sync_period_s) +
                                     " s): one late RPDO1 would stop the drive");
  }
}

void read_inclinometer(Section& s, InclinometerCanConfig& c, double sync_period_s) {
  const co::NodeId before = read_node(s, c.node);
  read_pdo_cob_id(s, "tpdo1_cob_id", c.tpdo1_cob_id, co::tpdo_cob_id(1, before),
                  co::tpdo_cob_id(1, c.node.node_id));
  if (s.has("resolution_mdeg")) {
    double v = c.resolution_mdeg.value_or(0);
    bool from_device = !c.resolution_mdeg.has_value();
    if (read_number_or_device(s, "resolution_mdeg", v, from_device, Range::closed(1, 65535))) {
      if (from_device) {
        c.resolution_mdeg.reset();
      } else if (v != std::floor(v)) {
        s.error("resolution_mdeg", "must be a whole number of 0.001 deg (object 0x6000)");
      } else {
        c.resolution_mdeg = static_cast<std::uint16_t>(v);
      }
    }
  }
  double offset_deg = c.mounting_offset_rad / kDegToRad;
  if (s.number("mounting_offset_deg", offset_deg, Range::closed(-90.0, 90.0))) {
    c.mounting_offset_rad = offset_deg * kDegToRad;
  }
  s.boolean("invert_sign", c.invert_sign);
  s.number("stale_after_s", c.stale_after_s, Range::positive());
  double max_deg = c.max_abs_angle_rad / kDegToRad;
  if (s.number("max_abs_angle_deg", max_deg, {0.0, 90.0, true, false})) {
    c.max_abs_angle_rad = max_deg * kDegToRad;
  }
  if (c.stale_after_s <= sync_period_s) {
    s.error("stale_after_s", "must exceed can.sync_period_s = " + std::to_string(sync_period_s) +
                                 " s, the period of the slope PDO");
  }
}

void read_buttons_can(Section& s, ButtonsConfig& b, double sync_period_s) {
  const co::NodeId before = read_node(s, b.node);
  read_pdo_cob_id(s, "tpdo1_cob_id", b.tpdo1_cob_id, co::tpdo_cob_id(1, before),
                  co::tpdo_cob_id(1, b.node.node_id));
  // The commissioned PDO carries one byte, 0x6000:01.
  read_unsigned_int(s, "forward_bit", b.forward_bit, 0, 7);
  read_unsigned_int(s, "backward_bit", b.backward_bit, 0, 7);
  s.boolean("active_low", b.active_low);
  read_unsigned_int(s, "debounce_samples", b.debounce_samples, 1, 1000);
  s.number("stale_after_s", b.stale_after_s, Range::non_negative());
  if (b.forward_bit == b.backward_bit) {
    s.error("backward_bit", "forward_bit and backward_bit are both " +
                                std::to_string(b.forward_bit) +
                                ": each button needs its own input");
  }
  if (b.stale_after_s != 0.0 && b.stale_after_s <= sync_period_s) {
    s.error("stale_after_s", "must exceed can.sync_period_s = " + std::to_string(sync_period_s) +
                                 " s, the period of the input PDO (or be 0: never stale)");
  }
}

// With GPIO buttons the hoist's two lines must be distinct from each other and the travel's
// (reported at buttons.gpio's keys: that is where the lines are given).
void check_hoist_lines(Section& gpio, const drivers::GpioInputsConfig& g) {
  if (g.hoist_up_line == g.hoist_down_line) {
    gpio.error("hoist_down_line", "hoist_up_line and hoist_down_line are both " +
                                      std::to_string(g.hoist_up_line) + " of " + g.chip +
                                      ": each button needs its own line");
  }
  for (const auto& [key, line] : {std::pair{"hoist_up_line", g.hoist_up_line},
                                  std::pair{"hoist_down_line", g.hoist_down_line}}) {
    if (line == g.forward_line || line == g.backward_line) {
      gpio.error(key, std::string(key) + " " + std::to_string(line) +
                          " is already a travel button (forward_line / backward_line): each "
                          "button needs its own line");
    }
  }
}

// hoist_lines: a hoist with GPIO buttons, whose up and down lines are read too.
void read_buttons_gpio(Section s, drivers::GpioInputsConfig& g, bool hoist_lines) {
  if (s.text("chip", g.chip) && g.chip.empty()) s.error("chip", "must name a GPIO chip");
  read_unsigned_int(s, "forward_line", g.forward_line, 0, 65535);
  read_unsigned_int(s, "backward_line", g.backward_line, 0, 65535);
  s.boolean("active_low", g.active_low);
  read_unsigned_int(s, "debounce_samples", g.debounce_samples, 1, 1000);
  if (s.text("consumer", g.consumer) && g.consumer.empty()) {
    s.error("consumer", "must not be empty (it labels the lines in gpioinfo)");
  }
  if (g.forward_line == g.backward_line) {
    s.error("backward_line", "forward_line and backward_line are both " +
                                 std::to_string(g.forward_line) + " of " + g.chip +
                                 ": each button needs its own line");
  }
  read_unsigned_int(s, "hoist_up_line", g.hoist_up_line, 0, 65535);
  read_unsigned_int(s, "hoist_down_line", g.hoist_down_line, 0, 65535);
  g.hoist_buttons = hoist_lines;
  if (hoist_lines) check_hoist_lines(s, g);
  s.finish();
}

struct NodeUse {
  Section* section;
  co::NodeId id;
  const char* who;
};

const char* node_key(const Section& s, const Section& can) {
  return &s == &can ? "master_node_id" : "node_id";
}

// A clash is reported at the key the file gives (a default has no line), naming the other.
void check_node_ids(Section& can, const std::vector<NodeUse>& nodes) {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (nodes[i].id != nodes[j].id) continue;
      const bool later_given = nodes[i].section->has(node_key(*nodes[i].section, can));
      const NodeUse& at = later_given ? nodes[i] : nodes[j];
      const NodeUse& other = later_given ? nodes[j] : nodes[i];
      at.section->error(node_key(*at.section, can), "node id " + std::to_string(at.id) +
                                                        " is already used by " + other.who +
                                                        ": node ids must be distinct");
    }
  }
}

void check_master_heartbeat(Section& s, const CanNodeConfig& n, std::uint16_t master_ms) {
  if (n.master_heartbeat_timeout_ms == 0) return;
  if (master_ms == 0) {
    s.error("master_heartbeat_timeout_ms",
            "the master sends no heartbeat (can.master_heartbeat_ms = 0): the node would stop "
            "at once; set 0 here or give the master a heartbeat");
  } else if (n.master_heartbeat_timeout_ms <= master_ms) {
    s.error("master_heartbeat_timeout_ms",
            "the node's consumer time " + std::to_string(n.master_heartbeat_timeout_ms) +
                " ms must exceed the master's heartbeat period can.master_heartbeat_ms = " +
                std::to_string(master_ms) + " ms");
  }
}

struct PdoUse {
  Section* section;
  const char* key;
  std::uint32_t id;
};

void check_pdo_ids(const std::vector<PdoUse>& pdos, const std::vector<co::NodeId>& nodes) {
  for (std::size_t i = 0; i < pdos.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (pdos[i].id != pdos[j].id) continue;
      const bool later_given = pdos[i].section->has(pdos[i].key);
      const PdoUse& at = later_given ? pdos[i] : pdos[j];
      const PdoUse& other = later_given ? pdos[j] : pdos[i];
      at.section->error(at.key, "COB-ID " + hex(at.id) + " is already used by " +
                                    other.section->path() + "." + other.key);
    }
    if (pdos[i].id == co::kSyncCobId) {
      pdos[i].section->error(pdos[i].key, "0x80 is the SYNC COB-ID");
    }
    for (co::NodeId n : nodes) {
      if (pdos[i].id == co::emcy_cob_id(n)) {
        pdos[i].section->error(
            pdos[i].key, hex(pdos[i].id) + " is the EMCY COB-ID of node " + std::to_string(n));
      }
    }
  }
}

}  // namespace

void derive_drive_speed_limits(DriveCanConfig& d, double cart_speed_max_mps) {
  if (!std::isfinite(cart_speed_max_mps) || cart_speed_max_mps <= 0.0) return;
  const double limit = kDriveSpeedLimitMargin * cart_speed_max_mps;
  if (!d.max_profile_velocity_given) d.max_profile_velocity_mps = limit;
  if (!d.max_motor_speed_given) d.max_motor_speed_mps = limit;
}

std::vector<std::string> can_config_warnings(const CanConfig& c) {
  std::vector<std::string> out;
  if (c.drive.mode != drivers::cia402::Mode::kCyclicSynchronousTorque) return out;
  const std::uint16_t heartbeat_ms = c.drive.node.master_heartbeat_timeout_ms;
  const std::uint16_t deadline_ms = c.drive.rpdo1_deadline_ms;
  if (deadline_ms == 0 && heartbeat_ms == 0) {
    out.push_back(
        "drive.mode torque with neither drive.rpdo1_deadline_ms nor "
        "drive.master_heartbeat_timeout_ms: if the daemon dies or freezes the drive keeps its "
        "last torque with nothing to stop it");
  } else if (deadline_ms == 0) {
    out.push_back(
        "drive.mode torque without drive.rpdo1_deadline_ms: if the daemon dies or "
        "freezes the drive keeps its last torque until its master heartbeat consumer "
        "(drive.master_heartbeat_timeout_ms = " +
        std::to_string(heartbeat_ms) + " ms) expires");
  } else if (heartbeat_ms == 0) {
    out.push_back(
        "drive.mode torque without drive.master_heartbeat_timeout_ms: only the RPDO "
        "deadline (" +
        std::to_string(deadline_ms) +
        " ms) stops the drive when the daemon dies; a drive that lacks 0x1400:05 keeps "
        "its last torque");
  }
  return out;
}

bool is_restricted_can_id(std::uint32_t id) {
  return id <= 0x07F || (id >= 0x101 && id <= 0x180) || (id >= 0x581 && id <= 0x5FF) ||
         (id >= 0x601 && id <= 0x67F) || (id >= 0x6E0 && id <= 0x6FF) ||
         (id >= 0x701 && id <= 0x77F) || id >= 0x780;
}

void read_can_config(Section& root, CanConfig& out) {
  Section can = root.child("can");
  read_can(can, out);
  Section drive = root.child("drive");
  read_drive(drive, out.drive);
  Section inclinometer = root.child("inclinometer");
  read_inclinometer(inclinometer, out.inclinometer, out.sync_period_s);
  Section buttons = root.child("buttons");
  int source = out.buttons.source == ButtonSource::kGpio ? 1 : 0;
  if (buttons.choice("source", {"can", "gpio"}, source)) {
    out.buttons.source = source == 1 ? ButtonSource::kGpio : ButtonSource::kCan;
  }
  Section buttons_can = buttons.child("can");
  read_buttons_can(buttons_can, out.buttons, out.sync_period_s);
  const bool with_hoist = root.has("hoist");
  read_buttons_gpio(buttons.child("gpio"), out.buttons.gpio,
                    with_hoist && out.buttons.source == ButtonSource::kGpio);
  Section hoist = root.child("hoist");
  if (with_hoist) {
    if (!out.hoist) out.hoist.emplace();
    read_hoist(hoist, *out.hoist);
    check_hoist_bits(hoist, *out.hoist, out.buttons);
  }

  // Across sections.
  const bool io_on_bus = out.buttons.source == ButtonSource::kCan;
  std::vector<NodeUse> nodes = {
      {&can, out.master_node_id, "can.master_node_id (the daemon)"},
      {&drive, out.drive.node.node_id, "drive.node_id"},
      {&inclinometer, out.inclinometer.node.node_id, "inclinometer.node_id"}};
  if (io_on_bus) nodes.push_back({&buttons_can, out.buttons.node.node_id, "buttons.can.node_id"});
  if (out.hoist) nodes.push_back({&hoist, out.hoist->node.node_id, "hoist.node_id"});
  check_node_ids(can, nodes);

  check_master_heartbeat(drive, out.drive.node, out.master_heartbeat_ms);
  check_rpdo_deadline(drive, out.drive, out.sync_period_s);
  check_master_heartbeat(inclinometer, out.inclinometer.node, out.master_heartbeat_ms);
  if (io_on_bus) check_master_heartbeat(buttons_can, out.buttons.node, out.master_heartbeat_ms);
  if (out.hoist) check_master_heartbeat(hoist, out.hoist->node, out.master_heartbeat_ms);

  std::vector<PdoUse> pdos = {{&drive, "tpdo1_cob_id", out.drive.tpdo1_cob_id},
                              {&drive, "tpdo2_cob_id", out.drive.tpdo2_cob_id},
                              {&drive, "rpdo1_cob_id", out.drive.rpdo1_cob_id},
                              {&inclinometer, "tpdo1_cob_id", out.inclinometer.tpdo1_cob_id}};
  if (io_on_bus) pdos.push_back({&buttons_can, "tpdo1_cob_id", out.buttons.tpdo1_cob_id});
  if (out.hoist) {
    pdos.push_back({&hoist, "tpdo1_cob_id", out.hoist->tpdo1_cob_id});
    pdos.push_back({&hoist, "tpdo2_cob_id", out.hoist->tpdo2_cob_id});
    pdos.push_back({&hoist, "rpdo1_cob_id", out.hoist->rpdo1_cob_id});
  }
  std::vector<co::NodeId> ids;
  for (const NodeUse& n : nodes) ids.push_back(n.id);
  check_pdo_ids(pdos, ids);

  try {
    const double load = bus_load(out, out.sync_period_s);
    if (load > 1.0) {
      can.error("bitrate_bps", "the cycle needs " + std::to_string(std::lround(load * 100.0)) +
                                   " % of the bus at this bit rate and can.sync_period_s");
    }
  } catch (const std::invalid_argument& e) {
    can.error("bitrate_bps", e.what());
  }

  if (with_hoist) hoist.finish();
  buttons_can.finish();
  buttons.finish();
  inclinometer.finish();
  drive.finish();
  can.finish();
}

}  // namespace antisway::config
