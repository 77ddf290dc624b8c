#pragma once
// A test acting as the CANopen master of crane-sim on the in-process bus, lockstep: start() powers
// the simulator up, send()/round_trip() put frames on the bus and let it answer, drain() collects
// what it sent, sdo() is one expedited request and its response. Shared by the crane-sim tests
// (travel drive, hoist drive, fault injection).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "drivers/can/inproc_bus.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {

class CraneSimMaster : public ::testing::Test {
 protected:
  using Bytes = std::array<std::uint8_t, 8>;
  static constexpr std::uint64_t kMasterMs = 1'000'000;

  // The simulator on the bus, powered up; frames_ holds its boot-up frames.
  void start(const SimScenario& scenario) {
    master_ = bus_.attach("master", 1 << 16);
    sim_ep_ = bus_.attach("crane-sim", 1 << 16);
    sim_ = std::make_unique<CraneSim>(*sim_ep_, scenario, Stepping::kLockstep);
    sim_->power_on(now_);
    frames_ = drain();
  }

  void send(std::uint32_t id, std::vector<std::uint8_t> data) {
    drivers::CanFrame f;
    f.id = id;
    f.len = static_cast<std::uint8_t>(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
    ASSERT_EQ(master_->send(f), drivers::SendResult::kSent);
  }

  std::vector<drivers::CanFrame> drain() {
    std::vector<drivers::CanFrame> out;
    drivers::CanFrame f;
    while (master_->receive(f)) out.push_back(f);
    return out;
  }

  // Sends, lets the simulator handle it, returns what came back.
  std::vector<drivers::CanFrame> round_trip(std::uint32_t id, std::vector<std::uint8_t> data) {
    send(id, std::move(data));
    sim_->poll(now_);
    return drain();
  }

  // One SDO request to `node` (0x600 + node) and its response (0x580 + node).
  Bytes sdo(std::uint8_t node, const Bytes& request) {
    send(0x600u + node, std::vector<std::uint8_t>(request.begin(), request.end()));
    sim_->poll(now_);
    for (const drivers::CanFrame& f : drain()) {
      if (f.id == 0x580u + node) return f.data;
    }
    ADD_FAILURE() << "no SDO response from node " << int(node);
    return {};
  }

  static const drivers::CanFrame* find(const std::vector<drivers::CanFrame>& frames,
                                       std::uint32_t id) {
    for (const drivers::CanFrame& f : frames) {
      if (f.id == id) return &f;
    }
    return nullptr;
  }

  static int count(const std::vector<drivers::CanFrame>& frames, std::uint32_t id) {
    int n = 0;
    for (const drivers::CanFrame& f : frames) n += f.id == id;
    return n;
  }

  drivers::InprocBus bus_;
  std::unique_ptr<drivers::InprocBus::Endpoint> master_, sim_ep_;
  std::unique_ptr<CraneSim> sim_;
  std::vector<drivers::CanFrame> frames_;
  std::uint64_t now_ = 1 * kMasterMs;
};

}  // namespace antisway::crane_sim
