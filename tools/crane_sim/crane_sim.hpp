#pragma once
// The simulated crane on a CAN bus: the CiA 402 drive, the CiA 410 inclinometer and the CiA 401
// I/O module sharing one bus endpoint, the nonlinear crane behind them, the sensor chain, the
// scenario's button timeline, disturbance and fault injections.
//
// Stepping:
//  - Lockstep: each SYNC received steps the physics by one period (0x1006 of the drive if set,
//    else the scenario's period_s): synchronous RPDO data takes effect, the drive computes its
//    force from the latest measurements, the plant advances, the sensors sample, then the
//    synchronous TPDOs go out. Results depend only on the frames, not on the machine's timing;
//    without SYNCs the simulated time stands still.
//  - Wall clock: the caller calls step() from its 1 kHz timer; SYNCs then only commit RPDOs and
//    trigger synchronous TPDOs.
// Communication timers (heartbeats, consumer timeouts, event timers) run on the time passed to
// poll(), in both modes.
//  - Free run after SYNC loss (lockstep, optional, set_free_run_after_ns): once SYNCs have
//    started and none came for that long, the physics steps on poll()'s clock from the last
//    SYNC on (catching up the gap at once), until the next SYNC. A crane does not stop when its
//    master dies: with it the drive's own reaction to the lost master heartbeat (0x1016) moves
//    the cart, which a lockstep plant without SYNCs would hide. The gap should be well above
//    the master's worst SYNC jitter, or late SYNCs let the plant run ahead of the master.
//  - Catch-up on late SYNCs (lockstep, optional, set_catch_up_on_sync): a SYNC that comes
//    periods late (the master's loop woke late and skipped them, as antiswayd's timer does)
//    first steps the physics through the periods it missed, the drive holding its last set-point
//    as a real one does, then steps once as usual; the master's loop catches up the same periods.
//    A SYNC's slot is the period it arrived in, on the grid of the earliest arrivals (a SYNC
//    comes late, never before its master's timer), as core::RtCycle counts its ticks.
//
// Hoist (issue 15, optional: the scenario's hoist section): node 4, Hoist402, on the same
// endpoint, and the plant is sim::CraneWithHoist (variable rope length, the hoist drive's speed
// loop and brake) instead of sim::NonlinearCrane. Each period is then stepped in sub-steps no
// longer than either drive's loop period; per sub-step the hoist node follows its controlword,
// the brake opens or closes with it, the plant advances, and the node checks its end stops.
// Without a hoist section nothing of this runs: the fixed-rope plant and the sub-steps are as
// before (test_crane_sim_hoist compares the two with the brake closed).
//
// Trace (optional, record_trace): the true plant after each physics step, with the drive's
// force and CiA 402 state and what triggered the step, kept in memory (written by the caller,
// write_trace_csv, so that a signal handler need not do I/O).
//
// External buttons (choice): frames on io.external_buttons_cob_id (default 0x203, the I/O
// module's RPDO1 COB-ID in the predefined connection set, unused by this I/O module) set the
// button state, byte 0 with the module's input bits (bit 0 forward, bit 1 backward by default):
//   cansend vcan0 203#01   press forward     cansend vcan0 203#00   release
// The state latches until the next such frame and is OR-ed with the scenario's timeline; the I/O
// module reports it in its own TPDO (0x183) at the next SYNC. It is accepted in every NMT state
// because it models a hand on the button, not CANopen traffic. Adopting frames that someone
// else sends on 0x183 was rejected: two producers of one COB-ID collide on a real bus, and the
// master would see two contradicting input PDOs per cycle. Frames on the I/O module's TPDO1
// COB-ID from another sender are counted (foreign_tpdo_frames) and logged once.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "tools/crane_sim/drive_402.hpp"
#include "tools/crane_sim/hoist_402.hpp"
#include "tools/crane_sim/inclinometer_410.hpp"
#include "tools/crane_sim/io_module_401.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/sim/crane_with_hoist.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::crane_sim {

enum class Stepping { kLockstep, kWallClock };

// What advanced the physics by one period.
enum class StepTrigger : std::uint8_t { kSync, kWallClock, kFreeRun, kCatchUp };
const char* to_string(StepTrigger trigger);

struct PlantTraceRow {
  double time_s = 0.0;  // simulated time after the step
  double cart_pos_m = 0.0;
  double cart_vel_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_rad_s = 0.0;
  double drive_force_n = 0.0;  // the drive's force during the step
  Cia402State drive_state = Cia402State::kNotReadyToSwitchOn;
  StepTrigger trigger = StepTrigger::kSync;
  std::uint8_t buttons = 0;  // the I/O module's input bits sampled after the step
  // With a hoist only (written only then):
  double rope_length_m = 0.0;
  double rope_speed_mps = 0.0;
  double hoist_force_n = 0.0;
  Cia402State hoist_state = Cia402State::kNotReadyToSwitchOn;
  bool brake_closed = true;
};

// CSV with a header: time_s,cart_pos_m,cart_vel_mps,theta_rad,theta_dot_rad_s,drive_force_n,
// drive_state,trigger,buttons (state as to_string(Cia402State), e.g. "operation enabled"; trigger
// sync, wall-clock or free-run; buttons the input bits in decimal). With `hoist` five columns
// follow: rope_length_m,rope_speed_mps,hoist_force_n,hoist_state,brake_closed (0/1); without
// it the header is exactly the one above. Returns false if the file cannot be written.
bool write_trace_csv(const std::string& path, const std::vector<PlantTraceRow>& rows,
                     bool hoist = false);

struct CraneSimCounters {
  std::uint64_t frames_received = 0;
  std::uint64_t syncs = 0;
  std::uint64_t steps = 0;
  std::uint64_t external_button_frames = 0;
  std::uint64_t foreign_tpdo_frames = 0;
  std::uint64_t free_run_steps = 0;
  std::uint64_t free_run_episodes = 0;
  std::uint64_t catch_up_steps = 0;  // periods a late SYNC stepped through
};

class CraneSim {
 public:
  // Throws std::invalid_argument for bad settings (see the devices).
  CraneSim(CanBus& bus, const SimScenario& scenario, Stepping stepping);

  // Boot-up of the three nodes (each sends its boot-up message, then pre-operational).
  void power_on(std::uint64_t now_ns);
  // Receives and handles every waiting frame, then runs the node timers.
  void poll(std::uint64_t now_ns);
  // One frame (poll() calls this for each frame received).
  void handle_frame(const CanFrame& frame, std::uint64_t now_ns);
  // One physics period.
  void step(StepTrigger trigger = StepTrigger::kWallClock);

  // Lockstep only; 0 (the default) turns it off. See the file comment.
  void set_free_run_after_ns(std::uint64_t gap_ns) { free_run_after_ns_ = gap_ns; }
  bool free_running() const { return free_running_; }
  // Lockstep only; off by default. See the file comment.
  void set_catch_up_on_sync(bool on) { catch_up_on_sync_ = on; }
  // Starts recording a trace row per step (`reserve_rows` reserved at once).
  void record_trace(std::size_t reserve_rows);
  const std::vector<PlantTraceRow>& trace() const { return trace_; }

  double time_s() const { return time_s_; }
  double period_s() const;
  Stepping stepping() const { return stepping_; }
  // The cart and pendulum (with a hoist: of the hoisting plant).
  const sim::PlantState& plant_state() const { return hoist_plant_ ? hoist_view_ : plant_.state(); }
  // The fixed-rope plant: not stepped when there is a hoist.
  sim::NonlinearCrane& plant() { return plant_; }
  double payload_velocity_mps() const;
  bool has_hoist() const { return hoist_.has_value(); }
  Hoist402& hoist() { return *hoist_; }  // has_hoist() only
  const sim::CraneWithHoist& hoist_plant() const { return *hoist_plant_; }
  const sim::SensorReadings& readings() const { return readings_; }
  Drive402& drive() { return drive_; }
  Inclinometer410& inclinometer() { return inclinometer_; }
  IoModule401& io() { return io_; }
  SlaveNode& node(SimDevice device);
  std::uint8_t external_buttons() const { return external_buttons_; }
  const CraneSimCounters& counters() const { return counters_; }
  const SimScenario& scenario() const { return scenario_; }

 private:
  void apply_faults();
  void free_run(std::uint64_t now_ns);
  void catch_up(std::uint64_t now_ns);
  std::uint8_t button_bits() const;
  void hoist_substep(double drive_force_n, double disturbance_n, double dt_s);
  void update_hoist_view();
  void close_brake_if_stopped();

  CanBus& bus_;
  SimScenario scenario_;
  Stepping stepping_;
  Drive402 drive_;
  Inclinometer410 inclinometer_;
  IoModule401 io_;
  sim::NonlinearCrane plant_;
  std::optional<Hoist402> hoist_;
  std::optional<sim::CraneWithHoist> hoist_plant_;
  sim::PlantState hoist_view_;  // the hoisting plant's cart and pendulum
  double hoist_force_n_ = 0.0;
  double last_force_n_ = 0.0;  // the travel drive's, last sub-step
  sim::CraneSensors sensors_;
  sim::SensorReadings readings_;
  double time_s_ = 0.0;
  std::uint8_t external_buttons_ = 0;
  std::vector<char> fault_active_;  // per scenario fault, sized once
  bool foreign_logged_ = false;
  const OdEntry* cycle_period_ = nullptr;
  CraneSimCounters counters_;
  std::uint64_t free_run_after_ns_ = 0;
  std::uint64_t last_sync_ns_ = 0;
  bool free_running_ = false;
  std::uint64_t free_run_steps_done_ = 0;  // since the last SYNC
  bool catch_up_on_sync_ = false;
  std::int64_t sync_origin_ns_ = 0;  // the slot grid of the SYNCs (earliest arrival seen)
  std::uint64_t sync_slot_ = 0;      // the last SYNC's slot
  bool tracing_ = false;
  std::vector<PlantTraceRow> trace_;
};

}  // namespace antisway::crane_sim
