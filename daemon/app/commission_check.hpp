// `antiswayd --commission-only`: the first step on a real crane. Commissions every node as the
// daemon does, reads back every object it wrote and prints written and read side by side, the
// identities found, the drive's own limits (0x6072 max torque, 0x607F max profile velocity,
// 0x6080 max motor speed, where the drive has them) and the bus load measured over a few seconds
// of the real cyclic traffic (RPDO1 with the drive held disabled, SYNC, the master heartbeat and
// whatever the nodes answer) against the configuration's estimate. The drive is never enabled;
// at the end every node is sent to NMT pre-operational (no PDO is processed) and the run exits.
// Blocking, on the caller's thread; not real-time.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/devices/commissioning.hpp"

namespace antisway::app {

class SimulatedPlant;

struct CommissionCheckOptions {
  double bus_load_window_s = 3.0;   // cyclic traffic measured for this long
  SimulatedPlant* plant = nullptr;  // polled while waiting (antiswayd-sim)
};

// One object written by commissioning and what the device answered when it was read back.
struct ReadBack {
  std::string node_name;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t written = 0;
  std::uint32_t mask = 0xFFFFFFFF;  // bits compared (a COB-ID's bit 30 is the device's own)
  bool read_ok = false;
  std::uint32_t read = 0;
  std::string error;  // the SDO failure when !read_ok
  std::string what;
  bool matches() const { return read_ok && ((written ^ read) & mask) == 0; }
};

// A limit of the drive's own dictionary; absent where the drive aborts the read.
struct DriveLimit {
  std::uint16_t index = 0;
  const char* what = "";
  bool present = false;
  std::uint32_t value = 0;
  std::string error;
};

struct CommissionCheckResult {
  bool commissioned = false;
  std::vector<drivers::CommissioningReport> reports;
  std::vector<std::string> node_names;  // of the reports, in order ("drive", ...)
  std::vector<ReadBack> read_back;
  std::vector<DriveLimit> drive_limits;
  double measured_frames_per_s = 0.0;
  double measured_load = 0.0;   // at worst-case bit stuffing, 1.0 = full
  double estimated_load = 0.0;  // the configuration's (what --check-config prints)
  bool all_read_back() const;   // every written object reads back as written
};

// What commissioning writes to one node, as objects with the values a read gives back. With the
// node's report: also the unused PDOs it found and left invalid (COB-ID bit 31 set), and without
// the optional writes the device lacks (the report's warnings say which).
std::vector<ReadBack> expected_objects(const drivers::NodeCommissioning& plan,
                                       const drivers::CommissioningReport* report = nullptr);

CommissionCheckResult run_commission_check(const config::DaemonConfig& config, drivers::CanBus& bus,
                                           const CommissionCheckOptions& options);

// The report, a line per object; the exit status of --commission-only is 0 when everything
// read back as written, else 1.
void print_commission_check(const CommissionCheckResult& result, std::FILE* out);

}  // namespace antisway::app
