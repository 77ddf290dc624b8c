// Fuzz target: arbitrary CAN frames into every frame decoder of the master side. The input is a
// few mapping bytes (a PDO mapping built from the input) and then a sequence of frames (see
// InputReader::frame), each fed to NMT, EMCY, PDO (the drive's, the inclinometer's and the fuzzed
// mapping), the heartbeat consumer, the SocketCAN error-frame decoder and the three device
// drivers. Nothing may crash, and what each decoder accepts must satisfy CiA 301: those checks
// are written from the spec, not from the decoders' code.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>

#include "drivers/can/can_error_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/operator_inputs.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

using namespace antisway::drivers;
using namespace antisway::drivers::canopen;

DriveScalingConfig scaling() {
  DriveScalingConfig s;
  s.counts_per_motor_revolution = 4096;
  s.gear_ratio = 10.0;
  s.wheel_radius_m = 0.05;
  s.rated_torque_mnm = 5000;
  return s;
}

Cia402DriveConfig drive_config(cia402::Mode mode) {
  Cia402DriveConfig c;
  c.node = 1;
  c.mode = mode;
  c.scaling = scaling();
  return c;
}

// The value of entry i read bit by bit from the payload (CiA 301 7.4.8: entries packed from bit
// 0 of byte 0 upwards, little-endian), sign-extended for INTEGERn.
std::int64_t expected_entry(const PdoMapping& m, std::size_t i, const CanFrame& f) {
  const PdoEntry& e = m.entry(i);
  std::uint64_t raw = 0;
  for (std::size_t bit = 0; bit < e.bit_length; ++bit) {
    const std::size_t at = m.bit_offset(i) + bit;
    if ((f.data[at / 8] >> (at % 8)) & 1u) raw |= std::uint64_t{1} << bit;
  }
  auto value = static_cast<std::int64_t>(raw);
  if (e.is_signed && (raw >> (e.bit_length - 1)) & 1u) {
    value -= std::int64_t{1} << e.bit_length;
  }
  return value;
}

void check_pdo(const PdoMapping& m, const CanFrame& f) {
  std::array<std::int64_t, PdoMapping::kMaxEntries> values{};
  const std::span<std::int64_t> out(values.data(), m.size());
  const PdoStatus status = decode_pdo(m, f, out);
  FUZZ_CHECK(to_string(status) != nullptr);
  if (f.rtr) {
    FUZZ_CHECK(status == PdoStatus::kRemoteFrame);
    return;
  }
  if (f.len < m.byte_length()) FUZZ_CHECK(status == PdoStatus::kFrameTooShort);
  if (f.len > m.byte_length()) FUZZ_CHECK(status == PdoStatus::kFrameTooLong);
  if (status != PdoStatus::kOk) return;
  FUZZ_CHECK(f.len == m.byte_length());
  for (std::size_t i = 0; i < m.size(); ++i) {
    FUZZ_CHECK(values[i] == expected_entry(m, i, f));
    FUZZ_CHECK(values[i] >= m.entry(i).min_value() && values[i] <= m.entry(i).max_value());
  }
  // Encoding the decoded values gives back the mapped bits.
  CanFrame again;
  FUZZ_CHECK(encode_pdo(m, out, again) == PdoStatus::kOk);
  FUZZ_CHECK(again.len == f.len);
  for (std::size_t bit = 0; bit < m.total_bits(); ++bit) {
    FUZZ_CHECK(((again.data[bit / 8] ^ f.data[bit / 8]) >> (bit % 8) & 1u) == 0);
  }
}

void check_nmt(const CanFrame& f) {
  if (const auto command = parse_nmt_command(f)) {
    FUZZ_CHECK(f.id == 0 && !f.extended && !f.rtr && f.len == 2);
    FUZZ_CHECK(command->node <= kMaxNodeId && command->node == f.data[1]);
    FUZZ_CHECK(static_cast<std::uint8_t>(command->command) == f.data[0]);
    FUZZ_CHECK(to_string(command->command) != nullptr);
  }
  if (const auto state = decode_nmt_state(f.data[0])) {
    const auto s = static_cast<std::uint8_t>(*state);
    FUZZ_CHECK(s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F);
    FUZZ_CHECK(s == (f.data[0] & 0x7F));
    FUZZ_CHECK(to_string(*state) != nullptr);
  }
}

void check_emcy(const CanFrame& f) {
  const EmcyDecodeResult r = decode_emcy(f);
  FUZZ_CHECK(r.reason != nullptr);
  if (r.status != EmcyDecodeStatus::kOk) return;
  FUZZ_CHECK(!f.extended && !f.rtr && f.id >= 0x081 && f.id <= 0x0FF && f.len == 8);
  FUZZ_CHECK(r.emcy.node == f.id - 0x080);
  FUZZ_CHECK(r.emcy.error_code == (f.data[0] | (f.data[1] << 8)));
  FUZZ_CHECK(r.emcy.error_register == f.data[2]);
  for (std::size_t i = 0; i < 5; ++i) FUZZ_CHECK(r.emcy.vendor[i] == f.data[3 + i]);
  FUZZ_CHECK(emcy_error_code_text(r.emcy.error_code) != nullptr);
  FUZZ_CHECK(!describe(r.emcy).empty());
  FUZZ_CHECK(!error_register_text(r.emcy.error_register).empty() || r.emcy.error_register == 0);
}

void check_error_frame(const CanFrame& f, BusState& state, CanErrorCounters& counters) {
  const CanErrorFrame e = decode_can_error_frame(f);
  FUZZ_CHECK((e.classes & can_error_class::kErrFlag) == 0);
  FUZZ_CHECK(e.bus_off == static_cast<bool>(e.classes & can_error_class::kBusOff));
  state = bus_state_after(state, e);
  if (e.bus_off) FUZZ_CHECK(state == BusState::kBusOff);
  (void)describe(e);
  counters.count(e);
}

void check_heartbeat(HeartbeatConsumer& consumer, const CanFrame& f, std::uint64_t now_ns) {
  const auto event = consumer.on_frame(f, now_ns);
  if (!event) return;
  FUZZ_CHECK(f.id == heartbeat_cob_id(event->node) && is_valid_node_id(event->node));
  FUZZ_CHECK(to_string(event->kind) != nullptr && event->reason != nullptr);
  if (event->kind == HeartbeatEventKind::kBootUp) FUZZ_CHECK(f.data[0] == 0 && f.len == 1);
  const NodeHeartbeatStatus status = consumer.status(event->node);
  FUZZ_CHECK(status.watched);
  if (event->kind != HeartbeatEventKind::kMalformed) FUZZ_CHECK(status.seen && !status.timed_out);
}

PdoMapping fuzzed_mapping(antisway::fuzz::InputReader& in) {
  PdoMapping m;
  const unsigned entries = in.u8() % 9;
  for (unsigned i = 0; i < entries; ++i) {
    const std::uint8_t b = in.u8();
    try {
      m.add(PdoEntry{0x2000, static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(b & 0x3F),
                     (b & 0x40) != 0});
    } catch (const std::invalid_argument&) {
      // A bad bit length or more than 64 bits: refused, which is what it must do.
    }
  }
  FUZZ_CHECK(m.total_bits() <= 64);
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  antisway::fuzz::InputReader in(data, size);
  const PdoMapping fuzzed = fuzzed_mapping(in);
  const PdoMapping mappings[] = {cia402_tpdo1_mapping(),
                                 cia402_tpdo2_mapping(),
                                 cia402_rpdo1_mapping(cia402::Mode::kCyclicSynchronousTorque),
                                 cia402_rpdo1_mapping(cia402::Mode::kCyclicSynchronousVelocity),
                                 cia410_tpdo1_mapping(),
                                 fuzzed};

  Cia402Drive cst(drive_config(cia402::Mode::kCyclicSynchronousTorque));
  Cia402Drive csv(drive_config(cia402::Mode::kCyclicSynchronousVelocity));
  Cia410Inclinometer inclinometer(Cia410InclinometerConfig{});
  Cia401Inputs buttons(Cia401InputsConfig{});
  HeartbeatConsumer heartbeats;
  heartbeats.watch(1, 250'000'000);
  heartbeats.watch(2, 250'000'000, 0);
  heartbeats.watch(3, 1);
  BusState bus_state = BusState::kErrorActive;
  CanErrorCounters error_counters;

  std::uint64_t now_ns = 1;
  std::array<HeartbeatEvent, 2> timeouts{};
  while (!in.empty()) {
    // Time advances by a fuzzed step; a frame carries it as its time stamp or not at all.
    const std::uint8_t step = in.u8();
    now_ns += std::uint64_t{step & 0x7Fu} * 1'000'000;
    CanFrame f = in.frame((step & 0x80) ? now_ns : 0);

    FUZZ_CHECK(f.len <= 8);
    (void)decode_cob_id(f.id);
    check_nmt(f);
    check_emcy(f);
    for (const PdoMapping& m : mappings) check_pdo(m, f);
    check_heartbeat(heartbeats, f, now_ns);
    FUZZ_CHECK(heartbeats.check_timeouts(now_ns, timeouts) <= timeouts.size());
    check_error_frame(f, bus_state, error_counters);

    for (Cia402Drive* drive : {&cst, &csv}) {
      const DriveFrameStatus s = drive->on_frame(f, now_ns);
      FUZZ_CHECK(to_string(s) != nullptr);
      const DriveFeedback& fb = drive->feedback();
      FUZZ_CHECK(std::isfinite(fb.velocity_mps) && std::isfinite(fb.position_m) &&
                 std::isfinite(fb.force_n));
      if (s == DriveFrameStatus::kTpdo1) FUZZ_CHECK(fb.have_status);
      if (s == DriveFrameStatus::kTpdo2) FUZZ_CHECK(fb.have_position);
    }
    inclinometer.on_frame(f, now_ns);
    const InclinometerReading reading = inclinometer.read(now_ns);
    FUZZ_CHECK(std::isfinite(reading.angle_rad) && to_string(reading.status) != nullptr);
    if (reading.ok()) FUZZ_CHECK(std::abs(reading.angle_rad) <= 0.5);

    buttons.on_frame(f, now_ns);
    const ButtonState b = buttons.update(now_ns);
    FUZZ_CHECK(!(b.forward && b.backward));
    if (buttons.health() != InputHealth::kOk) FUZZ_CHECK(!b.forward && !b.backward);
  }
  return 0;
}
