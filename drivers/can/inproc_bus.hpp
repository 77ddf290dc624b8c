#pragma once
// An in-process CAN bus for tests and for linking the simulated crane into one process: any number
// of endpoints (each a CanBus) attach to one hub; a frame sent by one endpoint is received by all
// others (never by itself, as with a raw socket's default), in send order.
//
// Each endpoint has a fixed-capacity receive queue allocated at attach time, so send() and
// receive() do not allocate; a frame arriving at a full queue is dropped and counted in the
// receiver's rx_overruns. A mutex guards the hub: this is a test bus, not a real-time one.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/can/can_filter.hpp"

namespace antisway::drivers {

class InprocBus {
 public:
  class Endpoint;

  // Called for every frame put on the bus, in bus order, after delivery (like candump on the
  // wire). `sender` is the endpoint's name. It may send on the bus from inside the hook (the
  // send lock is recursive), e.g. a scripted device that answers at once.
  using Observer = std::function<void(const CanFrame& frame, const std::string& sender)>;

  // Time stamp source (ns): with one, every frame is stamped when it is put on the bus, i.e. when
  // it reaches the receivers' queues (what the kernel's receive stamp is on a socket), however
  // late a receiver drains it. Without one, frames keep the sender's timestamp_ns (tests that
  // drive the loop on a made-up time pass their own). A bus beside a loop on CLOCK_MONOTONIC
  // (antiswayd-sim) takes monotonic_clock().
  using Clock = std::function<std::uint64_t()>;
  static Clock monotonic_clock();

  static constexpr std::size_t kDefaultQueueCapacity = 1024;

  InprocBus();
  ~InprocBus();
  InprocBus(const InprocBus&) = delete;
  InprocBus& operator=(const InprocBus&) = delete;

  // The endpoint may outlive the hub (it then sees a silent bus and kDown).
  std::unique_ptr<Endpoint> attach(std::string name,
                                   std::size_t queue_capacity = kDefaultQueueCapacity);

  void set_observer(Observer observer);
  void set_clock(Clock clock);

  std::uint64_t frames_on_bus() const;

 private:
  struct Core;
  std::shared_ptr<Core> core_;
};

class InprocBus::Endpoint final : public CanBus {
 public:
  ~Endpoint() override;
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  SendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& frame) override;
  BusState state() const override;
  BusCounters counters() const override;
  // Counts the attempt; with set_recovery_succeeds(true) the state goes back to error-active
  // ({true, "in-process bus: recovered"}), otherwise nothing changes ({true, "in-process bus:
  // recovery requested, bus unchanged"}). With a refusal set, returns {false, refusal}.
  RecoveryResult recover() override;

  // Empty (the default) receives everything.
  void set_filters(std::span<const CanFilter> filters);

  // Fault injection: while set, send() returns this result (counted as a socket would count it)
  // and the frame does not reach the bus. kQueueFull models ENOBUFS.
  void inject_send_result(std::optional<SendResult> result);
  // Fault injection: the state() reported (kErrorActive by default).
  void inject_state(BusState state);
  // Test controls for recover().
  void set_recovery_succeeds(bool succeeds);
  void set_recovery_refusal(const char* detail_literal);  // nullptr: no refusal (the default)
  unsigned recovery_attempts() const;

  std::size_t pending() const;
  const std::string& name() const { return name_; }

 private:
  friend class InprocBus;
  Endpoint(std::shared_ptr<Core> core, std::string name, std::size_t capacity);

  std::shared_ptr<Core> core_;
  std::string name_;
  // Guarded by core_->queue_mutex.
  std::vector<CanFrame> ring_;
  std::size_t head_ = 0, size_ = 0;
  std::vector<CanFilter> filters_;
  std::optional<SendResult> injected_send_;
  BusState state_ = BusState::kErrorActive;
  bool recovery_succeeds_ = false;
  const char* recovery_refusal_ = nullptr;
  unsigned recovery_attempts_ = 0;
  BusCounters counters_{};
  bool attached_ = true;
};

}  // namespace antisway::drivers
