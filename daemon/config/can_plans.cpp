#include "daemon/config/can_plans.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "drivers/devices/hoist_pdos.hpp"

namespace antisway::config {

namespace co = drivers::canopen;

namespace {

constexpr std::uint16_t kRatedTorqueIndex = 0x6076;         // u32, mNm
constexpr std::uint16_t kSlopeResolutionIndex = 0x6000;     // u16, 0.001 deg
constexpr std::uint16_t kCyclePeriodIndex = 0x1006;         // u32, us (CiA 301)
constexpr std::uint16_t kRpdo1CommIndex = 0x1400;           // RPDO1 communication parameter
constexpr std::uint8_t kEventTimerSub = 5;                  // u16, ms; for an RPDO the deadline
constexpr std::uint16_t kMaxTorqueIndex = 0x6072;           // u16, per mille of 0x6076
constexpr std::uint16_t kMaxProfileVelocityIndex = 0x607F;  // u32, velocity units
constexpr std::uint16_t kMaxMotorSpeedIndex = 0x6080;       // u32, rpm

std::uint64_t ns_from_s(double s) { return static_cast<std::uint64_t>(std::llround(s * 1e9)); }

// The part every node's plan shares.
drivers::NodeCommissioning node_plan(const char* name, const CanNodeConfig& n, const CanConfig& c) {
  drivers::NodeCommissioning p;
  p.name = name;
  p.node = n.node_id;
  p.identity = n.identity;
  if (n.heartbeat_producer_ms != 0) p.heartbeat_producer_ms = n.heartbeat_producer_ms;
  if (n.master_heartbeat_timeout_ms != 0) {
    p.heartbeat_consumers.push_back({c.master_node_id, n.master_heartbeat_timeout_ms});
  }
  return p;
}

std::uint32_t read_value(const drivers::CommissioningReport* report, std::uint16_t index,
                         const char* what) {
  const std::optional<std::uint32_t> v = report ? report->value(index, 0) : std::nullopt;
  if (!v) {
    char object[16];
    std::snprintf(object, sizeof(object), "0x%04X:00", static_cast<unsigned>(index));
    throw std::invalid_argument(std::string(what) + " (object " + object +
                                ") comes from the device, but no commissioning report holds it");
  }
  return *v;
}

// Everything but the rated torque, which only the driver's scaling needs.
drivers::Cia402DriveConfig drive_without_torque(const CanConfig& c) {
  drivers::Cia402DriveConfig d;
  d.node = c.drive.node.node_id;
  d.mode = c.drive.mode;
  d.scaling = c.drive.scaling;
  d.tpdo1_cob_id = c.drive.tpdo1_cob_id;
  d.tpdo2_cob_id = c.drive.tpdo2_cob_id;
  d.rpdo1_cob_id = c.drive.rpdo1_cob_id;
  return d;
}

// The drive's own limits in its units (drivers' scaling; the rated torque, which these do not
// need, may still be unknown).
void add_limit_writes(const DriveCanConfig& d, drivers::NodeCommissioning& p) {
  drivers::DriveScalingConfig sc = d.scaling;
  if (d.rated_torque_from_device) sc.rated_torque_mnm = 1.0;
  const drivers::DriveScaling scaling(sc);
  auto add = [&](std::uint16_t index, std::uint32_t value, std::uint8_t size, std::string what,
                 bool given) {
    drivers::SdoValueWrite w{index, 0, value, size, std::move(what)};
    w.optional = !given;
    w.read_back = true;
    p.writes.push_back(w);
  };
  if (d.max_profile_velocity_mps) {
    add(kMaxProfileVelocityIndex, scaling.speed_limit_units(*d.max_profile_velocity_mps).value, 4,
        "max profile velocity (drive.max_profile_velocity_mps = " +
            std::to_string(*d.max_profile_velocity_mps) + " m/s)",
        d.max_profile_velocity_given);
  }
  if (d.max_motor_speed_mps) {
    add(kMaxMotorSpeedIndex, scaling.motor_speed_limit_rpm(*d.max_motor_speed_mps).value, 4,
        "max motor speed in rpm (drive.max_motor_speed_mps = " +
            std::to_string(*d.max_motor_speed_mps) + " m/s)",
        d.max_motor_speed_given);
  }
  if (d.max_torque_permille) {
    add(kMaxTorqueIndex, *d.max_torque_permille, 2, "max torque (drive.max_torque_permille)", true);
  }
}

}  // namespace

drivers::NodeCommissioning drive_commissioning(const CanConfig& c) {
  const DriveCanConfig& d = c.drive;
  drivers::NodeCommissioning p = node_plan("drive", d.node, c);
  if (d.rated_torque_from_device) p.reads.push_back({kRatedTorqueIndex, 0, 4, "the rated torque"});
  p.pdos = drivers::cia402_pdos(drive_without_torque(c));
  if (d.write_cycle_period) {
    p.writes.push_back({kCyclePeriodIndex, 0,
                        static_cast<std::uint32_t>(std::llround(c.sync_period_s * 1e6)), 4,
                        "communication cycle period (can.sync_period_s)"});
  }
  if (d.rpdo1_deadline_ms != 0) {
    drivers::SdoValueWrite w{kRpdo1CommIndex, kEventTimerSub, d.rpdo1_deadline_ms, 2,
                             "RPDO1 event timer, the deadline (drive.rpdo1_deadline_ms)"};
    w.optional = !d.rpdo1_deadline_given;
    w.read_back = true;
    p.writes.push_back(w);
  }
  add_limit_writes(d, p);
  p.mode_of_operation = static_cast<std::int8_t>(d.mode);
  p.mode_change.clear_halt_before_mode_change = d.clear_halt_before_mode_change;
  return p;
}

drivers::NodeCommissioning inclinometer_commissioning(const CanConfig& c) {
  const InclinometerCanConfig& i = c.inclinometer;
  drivers::NodeCommissioning p = node_plan("inclinometer", i.node, c);
  if (!i.resolution_mdeg) {
    p.reads.push_back({kSlopeResolutionIndex, 0, 2, "the slope resolution"});
  }
  p.pdos = drivers::cia410_pdos(i.tpdo1_cob_id);
  return p;
}

drivers::NodeCommissioning io_module_commissioning(const CanConfig& c) {
  drivers::NodeCommissioning p = node_plan("I/O module", c.buttons.node, c);
  p.pdos = drivers::cia401_pdos(c.buttons.tpdo1_cob_id);
  return p;
}

drivers::NodeCommissioning hoist_commissioning(const CanConfig& c) {
  if (!c.hoist) throw std::invalid_argument("hoist commissioning: the configuration has no hoist");
  const HoistCanConfig& h = *c.hoist;
  drivers::NodeCommissioning p = node_plan("hoist drive", h.node, c);
  p.pdos = drivers::hoist_pdos(h.tpdo1_cob_id, h.tpdo2_cob_id, h.rpdo1_cob_id);
  p.writes.push_back({kCyclePeriodIndex, 0,
                      static_cast<std::uint32_t>(std::llround(c.sync_period_s * 1e6)), 4,
                      "communication cycle period (can.sync_period_s)"});
  p.mode_of_operation = static_cast<std::int8_t>(drivers::cia402::Mode::kCyclicSynchronousVelocity);
  return p;
}

std::vector<drivers::NodeCommissioning> commissioning_plans(const CanConfig& c) {
  std::vector<drivers::NodeCommissioning> plans = {drive_commissioning(c),
                                                   inclinometer_commissioning(c)};
  if (c.buttons.source == ButtonSource::kCan) plans.push_back(io_module_commissioning(c));
  if (c.hoist) plans.push_back(hoist_commissioning(c));
  return plans;
}

drivers::CommissioningOptions commissioning_options(const CanConfig& c) {
  drivers::CommissioningOptions o;
  o.sdo_response_timeout = std::chrono::nanoseconds(ns_from_s(c.sdo_timeout_s));
  return o;
}

std::vector<HeartbeatWatch> heartbeat_watches(const CanConfig& c) {
  std::vector<HeartbeatWatch> out;
  auto watch = [&](const CanNodeConfig& n) {
    if (n.heartbeat_timeout_ms != 0) {
      out.push_back({n.node_id, std::uint64_t{n.heartbeat_timeout_ms} * 1'000'000u});
    }
  };
  watch(c.drive.node);
  watch(c.inclinometer.node);
  if (c.buttons.source == ButtonSource::kCan) watch(c.buttons.node);
  if (c.hoist) watch(c.hoist->node);
  return out;
}

drivers::Cia402DriveConfig drive_config(const CanConfig& c,
                                        const drivers::CommissioningReport* report) {
  drivers::Cia402DriveConfig d = drive_without_torque(c);
  if (c.drive.rated_torque_from_device) {
    d.scaling.rated_torque_mnm = read_value(report, kRatedTorqueIndex, "the drive's rated torque");
  }
  return d;
}

drivers::Cia410InclinometerConfig inclinometer_config(const CanConfig& c,
                                                      const drivers::CommissioningReport* report) {
  const InclinometerCanConfig& i = c.inclinometer;
  drivers::Cia410InclinometerConfig out;
  out.node = i.node.node_id;
  out.tpdo1_cob_id = i.tpdo1_cob_id;
  out.resolution_millideg =
      i.resolution_mdeg ? *i.resolution_mdeg
                        : static_cast<std::uint16_t>(read_value(report, kSlopeResolutionIndex,
                                                                "the inclinometer's resolution"));
  out.mounting_offset_rad = i.mounting_offset_rad;
  out.invert_sign = i.invert_sign;
  out.stale_after_ns = ns_from_s(i.stale_after_s);
  out.sync_period_ns = ns_from_s(c.sync_period_s);  // TPDO1 is commissioned synchronous
  out.max_abs_angle_rad = i.max_abs_angle_rad;
  return out;
}

drivers::Cia401InputsConfig cia401_inputs_config(const CanConfig& c) {
  const ButtonsConfig& b = c.buttons;
  drivers::Cia401InputsConfig out;
  out.node = b.node.node_id;
  out.tpdo1_cob_id = b.tpdo1_cob_id;
  out.forward_bit = b.forward_bit;
  out.backward_bit = b.backward_bit;
  out.active_low = b.active_low;
  out.debounce_samples = b.debounce_samples;
  out.stale_after_ns = ns_from_s(b.stale_after_s);
  out.sync_period_ns = ns_from_s(c.sync_period_s);  // TPDO1 is commissioned synchronous
  if (c.hoist) {
    out.hoist_buttons = true;
    out.hoist_up_bit = c.hoist->up_bit;
    out.hoist_down_bit = c.hoist->down_bit;
  }
  return out;
}

drivers::GpioInputsConfig gpio_inputs_config(const CanConfig& c) { return c.buttons.gpio; }

}  // namespace antisway::config
