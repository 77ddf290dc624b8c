#include "drivers/can/inproc_bus.hpp"

#include <time.h>

#include <algorithm>
#include <stdexcept>

namespace antisway::drivers {

struct InprocBus::Core {
  // Serialises whole send operations (delivery + observer) so that every endpoint and the
  // observer see one bus order. Recursive so the observer may send.
  std::recursive_mutex send_mutex;
  // Guards the endpoint list and every endpoint's queue, filters and counters.
  mutable std::mutex queue_mutex;
  std::vector<Endpoint*> endpoints;
  Observer observer;
  Clock clock;
  std::uint64_t frames_on_bus = 0;
  bool alive = true;
};

InprocBus::InprocBus() : core_(std::make_shared<Core>()) {}

InprocBus::~InprocBus() {
  std::lock_guard send_lock(core_->send_mutex);
  std::lock_guard lock(core_->queue_mutex);
  core_->alive = false;
  for (Endpoint* e : core_->endpoints) e->attached_ = false;
  core_->endpoints.clear();
}

std::unique_ptr<InprocBus::Endpoint> InprocBus::attach(std::string name,
                                                       std::size_t queue_capacity) {
  if (queue_capacity == 0) {
    throw std::invalid_argument("InprocBus::attach(" + name + "): queue capacity must be > 0");
  }
  std::unique_ptr<Endpoint> endpoint(new Endpoint(core_, std::move(name), queue_capacity));
  std::lock_guard lock(core_->queue_mutex);
  core_->endpoints.push_back(endpoint.get());
  return endpoint;
}

void InprocBus::set_observer(Observer observer) {
  std::lock_guard send_lock(core_->send_mutex);
  core_->observer = std::move(observer);
}

void InprocBus::set_clock(Clock clock) {
  std::lock_guard send_lock(core_->send_mutex);
  core_->clock = std::move(clock);
}

InprocBus::Clock InprocBus::monotonic_clock() {
  return [] {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
           static_cast<std::uint64_t>(ts.tv_nsec);
  };
}

std::uint64_t InprocBus::frames_on_bus() const {
  std::lock_guard lock(core_->queue_mutex);
  return core_->frames_on_bus;
}

InprocBus::Endpoint::Endpoint(std::shared_ptr<Core> core, std::string name, std::size_t capacity)
    : core_(std::move(core)), name_(std::move(name)), ring_(capacity) {}

InprocBus::Endpoint::~Endpoint() {
  std::lock_guard send_lock(core_->send_mutex);
  std::lock_guard lock(core_->queue_mutex);
  auto& list = core_->endpoints;
  list.erase(std::remove(list.begin(), list.end(), this), list.end());
}

SendResult InprocBus::Endpoint::send(const CanFrame& frame) {
  std::lock_guard send_lock(core_->send_mutex);
  CanFrame stamped = frame;
  {
    std::lock_guard lock(core_->queue_mutex);
    if (injected_send_) {
      if (*injected_send_ == SendResult::kQueueFull) ++counters_.tx_queue_full;
      return *injected_send_;
    }
    if (!attached_) return SendResult::kError;
    if (state_ == BusState::kBusOff) return SendResult::kBusOff;
    if (state_ == BusState::kDown) return SendResult::kError;
    if (frame.len > 8) return SendResult::kError;
    if (core_->clock) stamped.timestamp_ns = core_->clock();
    for (Endpoint* receiver : core_->endpoints) {
      if (receiver == this || !passes_any(receiver->filters_, stamped)) continue;
      if (receiver->size_ == receiver->ring_.size()) {
        ++receiver->counters_.rx_overruns;
        continue;
      }
      const std::size_t tail = (receiver->head_ + receiver->size_) % receiver->ring_.size();
      receiver->ring_[tail] = stamped;
      ++receiver->size_;
    }
    ++counters_.tx_frames;
    ++core_->frames_on_bus;
  }
  if (core_->observer) core_->observer(stamped, name_);
  return SendResult::kSent;
}

bool InprocBus::Endpoint::receive(CanFrame& frame) {
  std::lock_guard lock(core_->queue_mutex);
  if (size_ == 0) return false;
  frame = ring_[head_];
  head_ = (head_ + 1) % ring_.size();
  --size_;
  ++counters_.rx_frames;
  return true;
}

BusState InprocBus::Endpoint::state() const {
  std::lock_guard lock(core_->queue_mutex);
  return attached_ ? state_ : BusState::kDown;
}

BusCounters InprocBus::Endpoint::counters() const {
  std::lock_guard lock(core_->queue_mutex);
  return counters_;
}

RecoveryResult InprocBus::Endpoint::recover() {
  std::lock_guard lock(core_->queue_mutex);
  ++recovery_attempts_;
  if (recovery_refusal_ != nullptr) return {false, recovery_refusal_};
  if (!recovery_succeeds_) return {true, "in-process bus: recovery requested, bus unchanged"};
  state_ = BusState::kErrorActive;
  return {true, "in-process bus: recovered"};
}

void InprocBus::Endpoint::set_recovery_succeeds(bool succeeds) {
  std::lock_guard lock(core_->queue_mutex);
  recovery_succeeds_ = succeeds;
}

void InprocBus::Endpoint::set_recovery_refusal(const char* detail_literal) {
  std::lock_guard lock(core_->queue_mutex);
  recovery_refusal_ = detail_literal;
}

unsigned InprocBus::Endpoint::recovery_attempts() const {
  std::lock_guard lock(core_->queue_mutex);
  return recovery_attempts_;
}

void InprocBus::Endpoint::set_filters(std::span<const CanFilter> filters) {
  std::lock_guard lock(core_->queue_mutex);
  filters_.assign(filters.begin(), filters.end());
}

void InprocBus::Endpoint::inject_send_result(std::optional<SendResult> result) {
  std::lock_guard lock(core_->queue_mutex);
  injected_send_ = result;
}

void InprocBus::Endpoint::inject_state(BusState state) {
  std::lock_guard lock(core_->queue_mutex);
  state_ = state;
}

std::size_t InprocBus::Endpoint::pending() const {
  std::lock_guard lock(core_->queue_mutex);
  return size_;
}

}  // namespace antisway::drivers
