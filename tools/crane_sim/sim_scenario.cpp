#include "tools/crane_sim/sim_scenario.hpp"

#include <cmath>
#include <set>
#include <string>

#include "common/config/yaml_section.hpp"
#include "tools/sim/hoist_plant.hpp"
#include "tools/sim/world_reader.hpp"

namespace antisway::crane_sim {

using config::Range;
using config::Section;

const char* to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::kSilent:
      return "silent";
    case FaultKind::kEmcy:
      return "emcy";
    case FaultKind::kFrozenSensor:
      return "frozen";
    case FaultKind::kDisconnected:
      return "disconnected";
    case FaultKind::kOutOfRange:
      return "out_of_range";
  }
  return "?";
}

const char* to_string(SimDevice device) {
  switch (device) {
    case SimDevice::kDrive:
      return "drive";
    case SimDevice::kInclinometer:
      return "inclinometer";
    case SimDevice::kIo:
      return "io";
    case SimDevice::kHoist:
      return "hoist";
  }
  return "?";
}

SimScenario paper_sim_scenario() {
  SimScenario s;
  s.plant.crane.cart_mass_kg = 49.4;
  s.plant.crane.payload_mass_kg = 10.0;
  s.plant.crane.rope_length_m = 1.5;
  s.plant.crane.cart_viscous_friction_ns_per_m = 10.0;
  s.plant.crane.rope_damping_nms_per_rad = 0.1;
  s.plant.crane.gravity_mps2 = 9.81;
  s.plant.coulomb_static_n = 150.0;
  s.plant.coulomb_sliding_n = 150.0;
  s.buttons = {{true, 1.0, 6.0}};
  s.disturbances = {{9.0, std::numeric_limits<double>::infinity(), 500.0}};
  return s;
}

namespace {

template <typename T>
void read_uint(Section& sec, const std::string& key, T& value, double lo, double hi) {
  int v = 0;
  if (sec.integer(key, v, Range::closed(lo, hi))) value = static_cast<T>(v);
}

// Unsigned 32-bit values do not fit an int: read as a number and check it is whole.
void read_u32(Section& sec, const std::string& key, std::uint32_t& value, double lo) {
  double v = 0.0;
  if (!sec.number(key, v, Range::closed(lo, 4294967295.0))) return;
  if (v != static_cast<double>(static_cast<std::uint64_t>(v))) {
    sec.error(key, "must be a whole number");
    return;
  }
  value = static_cast<std::uint32_t>(v);
}

void read_channel(Section& parent, const std::string& key, sim::SensorChannelParams& c) {
  Section sec = parent.child(key);
  sim::read_channel_noise_and_delay(sec, c);
  sec.finish();
}

void read_drive(Section sec, DriveSettings& d) {
  read_u32(sec, "encoder_increments_per_rev", d.encoder_increments_per_rev, 1);
  read_u32(sec, "gear_motor_revs", d.gear_motor_revs, 1);
  read_u32(sec, "gear_shaft_revs", d.gear_shaft_revs, 1);
  sec.number("wheel_radius_m", d.wheel_radius_m, Range::positive());
  read_u32(sec, "rated_torque_mnm", d.rated_torque_mnm, 1);
  read_uint(sec, "max_torque_permille", d.max_torque_permille, 0, 65535);
  sec.number("velocity_kp_n_per_mps", d.velocity_kp_n_per_mps, Range::non_negative());
  sec.number("velocity_ti_s", d.velocity_ti_s, Range::positive());
  sec.number("loop_period_s", d.loop_period_s, Range{0.0, 0.01, true, false});
  sec.number("profile_deceleration_mps2", d.profile_deceleration_mps2, Range::positive());
  sec.number("quick_stop_deceleration_mps2", d.quick_stop_deceleration_mps2, Range::positive());
  sec.number("velocity_window_mps", d.velocity_window_mps, Range::non_negative());
  int mode = d.initial_mode;
  if (sec.integer("initial_mode", mode)) {
    if (mode == 0 || mode == 9 || mode == 10) {
      d.initial_mode = static_cast<std::int8_t>(mode);
    } else {
      sec.error("initial_mode", "must be 0 (none), 9 (CSV) or 10 (CST)");
    }
  }
  sec.boolean("extra_default_pdos", d.extra_default_pdos);
  sec.finish();
}

void read_faults(Section& top, SimScenario& s) {
  for (Section f : top.list("faults")) {
    FaultInjection fault;
    f.number("at_s", fault.at_s, Range::non_negative());
    if (!f.has("at_s")) f.error("at_s", "required");
    f.number("until_s", fault.until_s, Range::non_negative());
    int device = 0, kind = 0;
    if (!f.choice("node", {"drive", "inclinometer", "io", "hoist"}, device) && !f.has("node")) {
      f.error("node", "required (drive, inclinometer, io or hoist)");
    }
    if (!f.choice("kind", {"silent", "emcy", "frozen", "disconnected", "out_of_range"}, kind) &&
        !f.has("kind")) {
      f.error("kind", "required (silent, emcy, frozen, disconnected or out_of_range)");
    }
    fault.device = static_cast<SimDevice>(device);
    fault.kind = static_cast<FaultKind>(kind);
    if (fault.device == SimDevice::kHoist && !s.hoist) {
      f.error("node", "no hoist: the file has no hoist section");
    }
    if (fault.kind == FaultKind::kEmcy) {
      read_uint(f, "code", fault.emcy_code, 1, 0xFFFF);
      read_uint(f, "error_register", fault.error_register, 0, 0xFF);
      if (f.has("until_s")) f.error("until_s", "an EMCY happens once: until_s does not apply");
    }
    if (fault.kind == FaultKind::kFrozenSensor && fault.device != SimDevice::kInclinometer) {
      f.error("node", "only the inclinometer can freeze");
    }
    if (fault.kind == FaultKind::kOutOfRange) {
      if (fault.device == SimDevice::kHoist) {
        f.number("rope_length_m", fault.rope_length_m, Range::positive());
        if (!f.has("rope_length_m")) f.error("rope_length_m", "required for the hoist");
      } else if (fault.device == SimDevice::kInclinometer) {
        f.number("slope_deg", fault.slope_deg);
        if (!std::isfinite(fault.slope_deg)) f.error("slope_deg", "must be finite");
      } else {
        f.error("node", "only the inclinometer and the hoist can read out of range");
      }
    }
    if (fault.until_s <= fault.at_s) f.error("until_s", "must be after at_s");
    f.finish();
    s.faults.push_back(fault);
  }
}

void read_hoist(Section sec, HoistSettings& h, const std::set<int>& other_nodes) {
  read_uint(sec, "node_id", h.node, 1, 127);
  if (other_nodes.count(h.node)) {
    sec.error("node_id", "node " + std::to_string(h.node) + " is already another node's");
  }
  sim::read_hoist_plant(sec, h);
  read_u32(sec, "encoder_increments_per_rev", h.encoder_increments_per_rev, 1);
  read_u32(sec, "gear_motor_revs", h.gear_motor_revs, 1);
  read_u32(sec, "gear_drum_revs", h.gear_drum_revs, 1);
  sec.number("drum_diameter_m", h.drum_diameter_m, Range::positive());
  read_uint(sec, "reeving", h.reeving, 1, 255);
  h.rope_length_at_reference_m = h.initial_rope_length_m;
  sec.number("rope_length_at_reference_m", h.rope_length_at_reference_m, Range::positive());
  int ref = h.reference_position_increments;
  if (sec.integer("reference_position_increments", ref)) h.reference_position_increments = ref;
  read_u32(sec, "rated_torque_mnm", h.rated_torque_mnm, 1);
  sec.number("velocity_window_mps", h.velocity_window_mps, Range::non_negative());
  sec.finish();
}

}  // namespace

SimScenario load_sim_scenario(const std::string& path) {
  config::IssueLog log(path);
  SimScenario s = paper_sim_scenario();
  YAML::Node root = config::parse_file(log);
  log.throw_if_any();
  Section top(log, root, "");

  sim::read_plant(top.child("plant"), s.plant);
  {
    Section sec = top.child("initial_state");
    sec.number("cart_pos_m", s.initial_state.cart_pos_m);
    sec.number("cart_vel_mps", s.initial_state.cart_vel_mps);
    sec.number("theta_rad", s.initial_state.theta_rad, Range::closed(-1.5, 1.5));
    sec.number("theta_dot_rad_s", s.initial_state.theta_dot_rad_s);
    sec.finish();
    s.initial_state.stuck = s.initial_state.cart_vel_mps == 0.0;
  }
  {
    Section sec = top.child("sensors");
    int seed = static_cast<int>(s.sensors.seed);
    if (sec.integer("seed", seed, Range::non_negative())) s.sensors.seed = seed;
    read_channel(sec, "cart_position", s.sensors.cart_position);
    read_channel(sec, "cart_velocity", s.sensors.cart_velocity);
    read_channel(sec, "theta", s.sensors.theta);
    sec.finish();
  }
  {
    Section sec = top.child("timing");
    sec.number("period_s", s.period_s, Range{0.0, 1.0, true, false});
    sec.finish();
  }
  {
    Section sec = top.child("nodes");
    read_uint(sec, "drive", s.drive.node, 1, 127);
    read_uint(sec, "inclinometer", s.inclinometer.node, 1, 127);
    read_uint(sec, "io", s.io.node, 1, 127);
    const std::set<int> ids = {s.drive.node, s.inclinometer.node, s.io.node};
    if (ids.size() != 3) sec.error("drive", "the three node ids must differ");
    sec.finish();
    if (top.has("hoist")) {
      s.hoist = HoistSettings{};
      read_hoist(top.child("hoist"), *s.hoist, ids);
    }
  }
  {
    Section sec = top.child("communication");
    read_uint(sec, "heartbeat_producer_ms", s.comm.heartbeat_producer_ms, 0, 65535);
    read_uint(sec, "master_node", s.comm.master_node, 0, 127);
    read_uint(sec, "master_heartbeat_timeout_ms", s.comm.master_heartbeat_timeout_ms, 0, 65535);
    int type = s.comm.tpdo_transmission_type;
    if (sec.integer("tpdo_transmission_type", type, Range::closed(0, 255))) {
      if (type <= 240 || type >= 254) {
        s.comm.tpdo_transmission_type = static_cast<std::uint8_t>(type);
      } else {
        sec.error("tpdo_transmission_type", "must be 0..240 (synchronous) or 254/255 (event)");
      }
    }
    read_uint(sec, "tpdo_event_timer_ms", s.comm.tpdo_event_timer_ms, 0, 65535);
    sec.finish();
  }
  read_drive(top.child("drive"), s.drive);
  {
    Section sec = top.child("inclinometer");
    int res = s.inclinometer.resolution_mdeg;
    if (sec.integer("resolution_mdeg", res)) {
      if (res == 1 || res == 10 || res == 100 || res == 1000) {
        s.inclinometer.resolution_mdeg = static_cast<std::uint16_t>(res);
      } else {
        sec.error("resolution_mdeg", "must be 1, 10, 100 or 1000 (CiA 410 object 0x6000)");
      }
    }
    sec.finish();
  }
  {
    Section sec = top.child("io");
    read_uint(sec, "forward_bit", s.io.forward_bit, 0, 7);
    read_uint(sec, "backward_bit", s.io.backward_bit, 0, 7);
    read_uint(sec, "hoist_up_bit", s.io.hoist_up_bit, 0, 7);
    read_uint(sec, "hoist_down_bit", s.io.hoist_down_bit, 0, 7);
    read_uint(sec, "external_buttons_cob_id", s.io.external_buttons_cob_id, 0, 0x7FF);
    if (s.io.forward_bit == s.io.backward_bit)
      sec.error("backward_bit", "must differ from forward_bit");
    const unsigned travel = (1u << s.io.forward_bit) | (1u << s.io.backward_bit);
    if (s.io.hoist_up_bit == s.io.hoist_down_bit) {
      sec.error("hoist_down_bit", "must differ from hoist_up_bit");
    } else if ((travel & (1u << s.io.hoist_up_bit)) != 0) {
      sec.error("hoist_up_bit", "must differ from the travel bits");
    } else if ((travel & (1u << s.io.hoist_down_bit)) != 0) {
      sec.error("hoist_down_bit", "must differ from the travel bits");
    }
    sec.finish();
  }
  {
    Section sec = top.child("scenario");
    sim::read_timeline(sec, s);
    sec.finish();
  }
  read_faults(top, s);
  top.finish();
  log.throw_if_any();
  return s;
}

}  // namespace antisway::crane_sim
