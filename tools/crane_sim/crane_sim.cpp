#include "tools/crane_sim/crane_sim.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "daemon/ctl/trace_csv.hpp"
#include "drivers/canopen/cob_id.hpp"

namespace antisway::crane_sim {

namespace {

NodeIdentity identity(std::uint32_t device_type, std::uint32_t product, const char* name,
                      NodeId node) {
  NodeIdentity id;
  id.device_type = device_type;
  id.vendor_id = 0x00000A5A;  // not a registered vendor: a simulation
  id.product_code = product;
  id.revision = 0x00010000;
  id.serial = 0x51000000u + node;
  id.device_name = name;
  return id;
}

// The devices quantise position and angle in their own units; the chain adds noise and delay.
sim::SensorParams chain_params(sim::SensorParams p) {
  p.cart_position.resolution = 0.0;
  p.cart_velocity.resolution = 0.0;
  p.theta.resolution = 0.0;
  return p;
}

}  // namespace

const char* to_string(StepTrigger trigger) {
  switch (trigger) {
    case StepTrigger::kSync:
      return "sync";
    case StepTrigger::kWallClock:
      return "wall-clock";
    case StepTrigger::kCatchUp:
      return "catch-up";
    case StepTrigger::kFreeRun:
      return "free-run";
  }
  return "?";
}

bool write_trace_csv(const std::string& path, const std::vector<PlantTraceRow>& rows, bool hoist) {
  std::string header =
      "time_s,cart_pos_m,cart_vel_mps,theta_rad,theta_dot_rad_s,drive_force_n,drive_state,trigger,"
      "buttons";
  if (hoist) header += ",rope_length_m,rope_speed_mps,hoist_force_n,hoist_state,brake_closed";
  return ctl::write_csv_file(
      path, header.c_str(), rows.size(), [&](std::string& out, std::size_t k) {
        const PlantTraceRow& r = rows[k];
        char line[256];
        const int n = std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g,%.6g,%s,%s,%u\n",
                                    r.time_s, r.cart_pos_m, r.cart_vel_mps, r.theta_rad,
                                    r.theta_dot_rad_s, r.drive_force_n, to_string(r.drive_state),
                                    to_string(r.trigger), unsigned{r.buttons});
        if (n > 0)
          out.append(line, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof line - 1));
        if (!hoist) return;
        const int m = std::snprintf(line, sizeof line, ",%.9g,%.9g,%.6g,%s,%d\n", r.rope_length_m,
                                    r.rope_speed_mps, r.hoist_force_n, to_string(r.hoist_state),
                                    r.brake_closed ? 1 : 0);
        if (m > 0 && !out.empty() && out.back() == '\n') {
          out.pop_back();
          out.append(line, std::min<std::size_t>(static_cast<std::size_t>(m), sizeof line - 1));
        }
      });
}

CraneSim::CraneSim(CanBus& bus, const SimScenario& scenario, Stepping stepping)
    : bus_(bus),
      scenario_(scenario),
      stepping_(stepping),
      // Device type 0x1000: profile number in the low 16 bits, CiA 402 additional info 0x0002
      // (servo drive), CiA 410 0x0001 (one axis), CiA 401 0x0001 (digital inputs).
      drive_(bus, scenario.drive,
             identity(0x00020192, 0x402, "crane-sim CiA 402 drive", scenario.drive.node),
             scenario.comm),
      inclinometer_(
          bus, scenario.inclinometer,
          identity(0x0001019A, 0x410, "crane-sim CiA 410 inclinometer", scenario.inclinometer.node),
          scenario.comm),
      io_(bus, scenario.io,
          identity(0x00010191, 0x401, "crane-sim CiA 401 I/O module", scenario.io.node),
          scenario.comm),
      plant_(scenario.plant),
      sensors_(chain_params(scenario.sensors)),
      fault_active_(scenario.faults.size(), 0) {
  plant_.reset(scenario.initial_state);
  if (scenario.hoist) {
    const HoistSettings& h = *scenario.hoist;
    hoist_.emplace(bus, h, identity(0x00020192, 0x402, "crane-sim CiA 402 hoist drive", h.node),
                   scenario.comm);
    hoist_plant_.emplace(sim::hoisting_plant_params(scenario.plant, h), h.drive, h.loop_period_s);
    const sim::HoistingState hs = sim::hoisting_state(scenario.initial_state, h);
    hoist_plant_->reset(hs);
    update_hoist_view();
    hoist_->update_feedback(hs.rope_length_m, 0.0, 0.0);
  }
  readings_ = sensors_.sample(plant_state());
  drive_.update_feedback(readings_);
  inclinometer_.update(readings_.theta_rad);
  io_.set_inputs(button_bits());
  cycle_period_ = drive_.od().find(0x1006, 0);
}

SlaveNode& CraneSim::node(SimDevice device) {
  switch (device) {
    case SimDevice::kDrive:
      return drive_;
    case SimDevice::kInclinometer:
      return inclinometer_;
    case SimDevice::kIo:
      break;
    case SimDevice::kHoist:
      if (hoist_) return *hoist_;
      throw std::invalid_argument("crane-sim: the scenario has no hoist");
  }
  return io_;
}

double CraneSim::payload_velocity_mps() const {
  return hoist_plant_ ? hoist_plant_->plant().payload_velocity_mps()
                      : plant_.payload_velocity_mps();
}

void CraneSim::update_hoist_view() {
  const sim::HoistingState& h = hoist_plant_->plant().state();
  hoist_view_.cart_pos_m = h.cart_pos_m;
  hoist_view_.cart_vel_mps = h.cart_vel_mps;
  hoist_view_.theta_rad = h.theta_rad;
  hoist_view_.theta_dot_rad_s = h.theta_dot_rad_s;
  hoist_view_.stuck = h.stuck;
}

// One loop period of the hoist node: its state machine opens or closes the brake, the plant
// advances, an end stop passed closes the brake at once.
void CraneSim::hoist_substep(double drive_force_n, double disturbance_n, double dt_s) {
  const double cart_n = drive_force_n + disturbance_n;
  hoist_->before_step(hoist_plant_->plant().state().rope_speed_mps,
                      hoist_plant_->drive().ramped_reference_mps());
  hoist_plant_->set_hoist_enabled(hoist_->brake_open(), cart_n);
  hoist_force_n_ =
      hoist_plant_->step(drive_force_n, disturbance_n, hoist_->speed_reference_mps(), dt_s);
  const sim::HoistingState& h = hoist_plant_->plant().state();
  hoist_->update_feedback(h.rope_length_m, h.rope_speed_mps, hoist_force_n_);
  if (!hoist_->brake_open()) hoist_plant_->set_hoist_enabled(false, cart_n);
  update_hoist_view();
}

double CraneSim::period_s() const {
  const std::int64_t us = cycle_period_ ? cycle_period_->value : 0;
  return us > 0 ? static_cast<double>(us) * 1e-6 : scenario_.period_s;
}

void CraneSim::power_on(std::uint64_t now_ns) {
  drive_.power_on(now_ns);
  inclinometer_.power_on(now_ns);
  io_.power_on(now_ns);
  if (hoist_) hoist_->power_on(now_ns);
}

std::uint8_t CraneSim::button_bits() const {
  return static_cast<std::uint8_t>(
      io_.button_bits(scenario_.forward_pressed(time_s_), scenario_.backward_pressed(time_s_)) |
      io_.hoist_bits(scenario_.hoist_up_pressed(time_s_), scenario_.hoist_down_pressed(time_s_)) |
      external_buttons_);
}

void CraneSim::apply_faults() {
  for (std::size_t i = 0; i < scenario_.faults.size(); ++i) {
    const FaultInjection& f = scenario_.faults[i];
    const bool active = time_s_ >= f.at_s && time_s_ < f.until_s;
    if (active == static_cast<bool>(fault_active_[i])) continue;
    if (f.kind == FaultKind::kEmcy && !active) continue;  // an EMCY fires once
    fault_active_[i] = active;
    SlaveNode& target = node(f.device);
    spdlog::warn("t={:.3f} s: fault injection {} on node {} {}", time_s_, to_string(f.kind),
                 target.id(), active ? "starts" : "ends");
    switch (f.kind) {
      case FaultKind::kSilent:
        target.set_silent(active);
        break;
      case FaultKind::kFrozenSensor:
        inclinometer_.set_frozen(active);
        break;
      case FaultKind::kDisconnected:
        target.set_disconnected(active);
        break;
      case FaultKind::kOutOfRange:
        if (f.device == SimDevice::kHoist) {
          hoist_->set_reported_rope(active ? std::optional<double>(f.rope_length_m) : std::nullopt);
        } else {
          inclinometer_.set_out_of_range(active, f.slope_deg);
        }
        break;
      case FaultKind::kEmcy:
        if (f.device == SimDevice::kDrive) {
          drive_.raise_fault(f.emcy_code, f.error_register);
        } else if (f.device == SimDevice::kHoist) {
          hoist_->raise_fault(f.emcy_code, f.error_register);
        } else {
          target.send_emcy(f.emcy_code, f.error_register);
        }
        break;
    }
  }
}

void CraneSim::record_trace(std::size_t reserve_rows) {
  tracing_ = true;
  trace_.reserve(reserve_rows);
}

void CraneSim::step(StepTrigger trigger) {
  const double dt = period_s();
  apply_faults();
  // The drive's own loop at its own rate: the first sub-step on the sensor chain's reading (the
  // one its PDOs report), the others on its encoder directly; the disturbance and the buttons
  // change only at whole periods.
  double loop_s = scenario_.drive.loop_period_s;
  if (hoist_) {
    const double hoist_s = scenario_.hoist->loop_period_s;
    loop_s = loop_s > 0.0 ? std::min(loop_s, hoist_s) : hoist_s;
  }
  const int substeps =
      loop_s > 0.0 ? std::max(1, static_cast<int>(std::ceil(dt / loop_s - 1e-9))) : 1;
  const double sub_dt = dt / substeps;
  const double disturbance_n = scenario_.disturbance_n(time_s_);
  double force_n = 0.0;
  sim::SensorReadings drive_view = readings_;
  for (int k = 0; k < substeps; ++k) {
    if (k > 0) {
      drive_view.cart_pos_m = plant_state().cart_pos_m;
      drive_view.cart_vel_mps = plant_state().cart_vel_mps;
    }
    force_n = drive_.compute_force_n(drive_view, sub_dt);
    if (hoist_) {
      hoist_substep(force_n, disturbance_n, sub_dt);
    } else {
      plant_.step(force_n, disturbance_n, sub_dt);
    }
  }
  last_force_n_ = force_n;
  ++counters_.steps;
  time_s_ = static_cast<double>(counters_.steps) * dt;
  readings_ = sensors_.sample(plant_state());
  drive_.update_feedback(readings_);
  inclinometer_.update(readings_.theta_rad);
  io_.set_inputs(button_bits());  // sampled at the same instant as the sensors
  if (tracing_) {
    const sim::PlantState& x = plant_state();
    trace_.push_back({time_s_, x.cart_pos_m, x.cart_vel_mps, x.theta_rad, x.theta_dot_rad_s,
                      force_n, drive_.state(), trigger, button_bits()});
    if (hoist_) {
      PlantTraceRow& r = trace_.back();
      const sim::HoistingState& h = hoist_plant_->plant().state();
      r.rope_length_m = h.rope_length_m;
      r.rope_speed_mps = h.rope_speed_mps;
      r.hoist_force_n = hoist_force_n_;
      r.hoist_state = hoist_->state();
      r.brake_closed = h.brake_closed;
    }
  }
}

void CraneSim::handle_frame(const CanFrame& frame, std::uint64_t now_ns) {
  ++counters_.frames_received;
  if (!frame.extended && !frame.rtr && frame.id == drivers::canopen::kSyncCobId) {
    ++counters_.syncs;
    if (stepping_ == Stepping::kLockstep && catch_up_on_sync_) catch_up(now_ns);
    last_sync_ns_ = now_ns;
    if (free_running_) {
      free_running_ = false;
      spdlog::info("SYNC again after {} free-running step(s): lockstep", free_run_steps_done_);
    }
    free_run_steps_done_ = 0;
    drive_.on_sync();
    inclinometer_.on_sync();
    io_.on_sync();
    if (hoist_) hoist_->on_sync();
    if (stepping_ == Stepping::kLockstep) step(StepTrigger::kSync);
    drive_.transmit_sync_pdos();
    inclinometer_.transmit_sync_pdos();
    io_.transmit_sync_pdos();
    if (hoist_) hoist_->transmit_sync_pdos();
    return;
  }
  const std::uint32_t external = scenario_.io.external_buttons_cob_id;
  if (external != 0 && !frame.extended && !frame.rtr && frame.id == external) {
    ++counters_.external_button_frames;
    const std::uint8_t mask =
        static_cast<std::uint8_t>(io_.button_bits(true, true) | io_.hoist_bits(true, true));
    const auto bits = static_cast<std::uint8_t>(frame.len >= 1 ? frame.data[0] & mask : 0);
    if (bits != external_buttons_) {
      spdlog::info("external buttons: 0x{:02X}", bits);
    }
    external_buttons_ = bits;
    io_.set_inputs(button_bits());
    return;
  }
  if (!frame.extended && frame.id == (io_.tpdo_cob_id(1) & 0x7FFu)) {
    ++counters_.foreign_tpdo_frames;
    if (!foreign_logged_) {
      foreign_logged_ = true;
      spdlog::warn(
          "another sender uses the I/O module's TPDO1 COB-ID 0x{:03X}: ignored (press buttons "
          "with frames on 0x{:03X})",
          frame.id, external);
    }
    return;
  }
  drive_.on_frame(frame, now_ns);
  inclinometer_.on_frame(frame, now_ns);
  io_.on_frame(frame, now_ns);
  if (hoist_) {
    hoist_->on_frame(frame, now_ns);
    close_brake_if_stopped();  // a controlword by SDO (disable, shutdown) brakes now
  }
}

// Before the SYNC's own step, with the set-points of the last SYNC still in force: the periods
// since the last SYNC's slot but one. A SYNC's slot is the period it came in on the grid of the
// earliest arrivals (a SYNC can come late, never before its master's timer), as core::RtCycle
// counts its ticks.
void CraneSim::catch_up(std::uint64_t now_ns) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s() * 1e9));
  const auto now = static_cast<std::int64_t>(now_ns);
  if (period_ns <= 0) return;
  if (counters_.syncs == 1) {  // the first SYNC sets the grid
    sync_origin_ns_ = now;
    sync_slot_ = 0;
    return;
  }
  const std::int64_t since = now - sync_origin_ns_;
  const std::uint64_t slot = since > 0 ? static_cast<std::uint64_t>(since / period_ns) : 0;
  const std::uint64_t next = std::max(sync_slot_ + 1, slot);
  std::uint64_t missed = next - sync_slot_ - 1;
  missed = missed > free_run_steps_done_ ? missed - free_run_steps_done_ : 0;
  constexpr std::uint64_t kMaxCatchUpSteps = 5000;  // as the free run: a long stall is skipped
  missed = std::min(missed, kMaxCatchUpSteps);
  for (std::uint64_t k = 0; k < missed; ++k) {
    step(StepTrigger::kCatchUp);
    ++counters_.catch_up_steps;
  }
  sync_slot_ = next;
  sync_origin_ns_ = std::min(sync_origin_ns_, now - static_cast<std::int64_t>(next) * period_ns);
}

void CraneSim::free_run(std::uint64_t now_ns) {
  if (stepping_ != Stepping::kLockstep || free_run_after_ns_ == 0 || counters_.syncs == 0) return;
  if (now_ns < last_sync_ns_ + free_run_after_ns_) return;
  const auto period_ns = static_cast<std::uint64_t>(period_s() * 1e9);
  if (period_ns == 0) return;
  if (!free_running_) {
    free_running_ = true;
    ++counters_.free_run_episodes;
    spdlog::warn("t={:.3f} s: no SYNC for {} ms: the physics runs on the wall clock", time_s_,
                 (now_ns - last_sync_ns_) / 1'000'000u);
  }
  // The periods since the last SYNC, caught up at once; a stall of this process beyond a few
  // seconds is skipped rather than raced through.
  constexpr std::uint64_t kMaxCatchUpSteps = 5000;
  const std::uint64_t due = (now_ns - last_sync_ns_) / period_ns;
  if (due > free_run_steps_done_ + kMaxCatchUpSteps) free_run_steps_done_ = due - kMaxCatchUpSteps;
  while (free_run_steps_done_ < due) {
    step(StepTrigger::kFreeRun);
    ++free_run_steps_done_;
    ++counters_.free_run_steps;
  }
}

void CraneSim::poll(std::uint64_t now_ns) {
  CanFrame frame;
  while (bus_.receive(frame)) handle_frame(frame, now_ns);
  free_run(now_ns);  // before the timers: the plant moved while the consumer timer ran
  drive_.poll(now_ns);
  inclinometer_.poll(now_ns);
  io_.poll(now_ns);
  if (hoist_) {
    hoist_->poll(now_ns);
    close_brake_if_stopped();  // a fault from the timers (lost master heartbeat) brakes now
  }
}

void CraneSim::close_brake_if_stopped() {
  if (hoist_->brake_open() || hoist_plant_->plant().state().brake_closed) return;
  hoist_plant_->set_hoist_enabled(false, last_force_n_ + scenario_.disturbance_n(time_s_));
  update_hoist_view();
}

}  // namespace antisway::crane_sim
