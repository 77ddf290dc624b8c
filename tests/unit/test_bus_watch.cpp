// BusWatch against hand-computed times: which action each transition gives, once, and when the
// recovery attempts fall due (intervals 0.1, 0.2, 0.4, ... s capped at max_recovery_s).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "daemon/core/bus_watch.hpp"

namespace antisway::core {
namespace {

using drivers::BusState;

std::int64_t ms(double v) { return std::llround(v * 1'000'000.0); }

TEST(BusWatch, ErrorActiveAndWarningNeedNoAction) {
  BusWatch w;
  EXPECT_EQ(w.update(ms(0), BusState::kErrorActive, 0), BusAction::kNone);
  EXPECT_FALSE(w.state_changed());
  EXPECT_EQ(w.update(ms(1), BusState::kErrorWarning, 3), BusAction::kNone);
  EXPECT_TRUE(w.state_changed());  // the caller may log the warning
  EXPECT_EQ(w.state(), BusState::kErrorWarning);
  EXPECT_STREQ(w.reason(), "CAN error-warning");
  EXPECT_EQ(w.update(ms(2), BusState::kErrorWarning, 4), BusAction::kNone);
  EXPECT_FALSE(w.state_changed());
  EXPECT_EQ(w.update(ms(3), BusState::kErrorActive, 5), BusAction::kNone);
  EXPECT_EQ(w.recovery_attempts(), 0u);
  EXPECT_EQ(w.next_recovery_ns(), -1);
}

TEST(BusWatch, ErrorPassiveWithTrafficIsAControlledStopOnce) {
  BusWatch w;                                   // traffic window 20 ms
  w.update(ms(0), BusState::kErrorActive, 10);  // baseline
  w.update(ms(1), BusState::kErrorActive, 12);  // frames seen at 1 ms
  EXPECT_EQ(w.update(ms(10), BusState::kErrorPassive, 12), BusAction::kControlledStop);
  EXPECT_STREQ(w.reason(), "CAN error-passive, bus still carries frames: controlled stop");
  EXPECT_EQ(w.update(ms(11), BusState::kErrorPassive, 13), BusAction::kNone);
  EXPECT_EQ(w.update(ms(12), BusState::kErrorPassive, 14), BusAction::kNone);
}

TEST(BusWatch, ErrorPassiveOnASilentBusIsAFault) {
  BusWatch w;
  w.update(ms(0), BusState::kErrorActive, 7);  // baseline: these 7 frames are not "recent"
  EXPECT_EQ(w.update(ms(1), BusState::kErrorPassive, 7), BusAction::kFault);
  EXPECT_STREQ(w.reason(), "CAN error-passive, no frame received within the traffic window: fault");
  EXPECT_EQ(w.update(ms(2), BusState::kErrorPassive, 7), BusAction::kNone);
}

TEST(BusWatch, TrafficWindowBoundary) {
  // Frame seen at 1 ms; window 20 ms: passive at 21 ms still has traffic, at 21.001 ms not.
  BusWatch a, b;
  for (BusWatch* w : {&a, &b}) {
    w->update(ms(0), BusState::kErrorActive, 0);
    w->update(ms(1), BusState::kErrorActive, 1);
  }
  EXPECT_EQ(a.update(ms(21), BusState::kErrorPassive, 1), BusAction::kControlledStop);
  EXPECT_EQ(b.update(ms(21.001), BusState::kErrorPassive, 1), BusAction::kFault);
}

TEST(BusWatch, PassiveBusFallingSilentEscalatesOnceToFault) {
  BusWatch w;
  w.update(ms(0), BusState::kErrorActive, 0);
  EXPECT_EQ(w.update(ms(1), BusState::kErrorPassive, 1), BusAction::kControlledStop);
  EXPECT_EQ(w.update(ms(15), BusState::kErrorPassive, 2), BusAction::kNone);  // last frame 15 ms
  EXPECT_EQ(w.update(ms(35), BusState::kErrorPassive, 2), BusAction::kNone);  // 20 ms: still ok
  EXPECT_EQ(w.update(ms(36), BusState::kErrorPassive, 2), BusAction::kFault);
  EXPECT_STREQ(w.reason(), "CAN error-passive and the bus fell silent: fault");
  EXPECT_EQ(w.update(ms(37), BusState::kErrorPassive, 2), BusAction::kNone);
  EXPECT_EQ(w.update(ms(80), BusState::kErrorPassive, 2), BusAction::kNone);
}

TEST(BusWatch, PassiveBackToActiveWithoutBusOffIsNoRecovery) {
  BusWatch w;
  w.update(ms(0), BusState::kErrorActive, 0);
  EXPECT_EQ(w.update(ms(1), BusState::kErrorPassive, 1), BusAction::kControlledStop);
  EXPECT_EQ(w.update(ms(2), BusState::kErrorActive, 2), BusAction::kNone);
  // A second passive episode is a new transition: reported again.
  EXPECT_EQ(w.update(ms(3), BusState::kErrorPassive, 3), BusAction::kControlledStop);
}

// Records the times (ms) at which each action was returned, updating every millisecond.
struct Timeline {
  std::vector<double> faults, attempts, recovered, stops;
  void run(BusWatch& w, double from_ms, double to_ms, BusState state) {
    for (double t = from_ms; t < to_ms + 1e-9; t += 1.0) {
      switch (w.update(ms(t), state, 0)) {
        case BusAction::kFault:
          faults.push_back(t);
          break;
        case BusAction::kAttemptRecovery:
          attempts.push_back(t);
          break;
        case BusAction::kRecovered:
          recovered.push_back(t);
          break;
        case BusAction::kControlledStop:
          stops.push_back(t);
          break;
        case BusAction::kNone:
          break;
      }
    }
  }
};

TEST(BusWatch, BusOffFaultsThenAttemptsRecoveryWithDoublingCappedBackOff) {
  BusWatch w({0.02, 0.1, 0.5});
  Timeline tl;
  tl.run(w, 0, 999, BusState::kErrorActive);
  tl.run(w, 1000, 2799, BusState::kBusOff);
  // Fault at 1000 ms; intervals 100, 200, 400, then capped at 500 ms.
  EXPECT_EQ(tl.faults, (std::vector<double>{1000}));
  EXPECT_EQ(tl.attempts, (std::vector<double>{1100, 1300, 1700, 2200, 2700}));
  EXPECT_EQ(w.recovery_attempts(), 5u);
  EXPECT_EQ(w.next_recovery_ns(), ms(3200));
  EXPECT_EQ(w.update(ms(2800), BusState::kErrorActive, 0), BusAction::kRecovered);
  EXPECT_STREQ(w.reason(), "CAN back to error-active after bus-off/down: recovered");
  EXPECT_EQ(w.update(ms(2801), BusState::kErrorActive, 0), BusAction::kNone);
  EXPECT_EQ(w.next_recovery_ns(), -1);
  EXPECT_EQ(w.recovery_attempts(), 5u);  // kept for the status until the next episode

  // The back-off starts again from 100 ms.
  Timeline again;
  again.run(w, 3000, 3350, BusState::kBusOff);
  EXPECT_EQ(again.faults, (std::vector<double>{3000}));
  EXPECT_EQ(again.attempts, (std::vector<double>{3100, 3300}));
  EXPECT_EQ(w.recovery_attempts(), 2u);
  EXPECT_EQ(w.total_recovery_attempts(), 7u);
}

TEST(BusWatch, DefaultBackOffReachesFiveSeconds) {
  BusWatch w;  // 0.1 s doubling, capped at 5 s
  Timeline tl;
  tl.run(w, 0, 0, BusState::kErrorActive);
  tl.run(w, 1, 17000, BusState::kBusOff);
  // 1 + 100, +200, +400, +800, +1600, +3200, +5000, +5000 ms.
  EXPECT_EQ(tl.attempts, (std::vector<double>{101, 301, 701, 1501, 3101, 6301, 11301, 16301}));
  EXPECT_EQ(tl.faults, (std::vector<double>{1}));
}

TEST(BusWatch, InterfaceDownIsLikeBusOffAndSwitchingBetweenThemIsNoNewFault) {
  BusWatch w({0.02, 0.1, 5.0});
  Timeline tl;
  tl.run(w, 0, 0, BusState::kErrorActive);
  EXPECT_EQ(w.update(ms(1), BusState::kDown, 0), BusAction::kFault);
  EXPECT_STREQ(w.reason(), "CAN interface down: fault");
  tl.run(w, 2, 50, BusState::kDown);
  tl.run(w, 51, 400, BusState::kBusOff);  // the schedule continues: 101, 301
  EXPECT_TRUE(tl.faults.empty());
  EXPECT_EQ(tl.attempts, (std::vector<double>{101, 301}));
  EXPECT_STREQ(w.reason(), "CAN bus-off");
  EXPECT_EQ(w.update(ms(401), BusState::kErrorWarning, 0), BusAction::kRecovered);
  EXPECT_STREQ(w.reason(), "CAN back to error-warning after bus-off/down: recovered");
}

TEST(BusWatch, BusOffBackThroughErrorPassiveRecoversOnlyAtErrorActive) {
  BusWatch w;
  w.update(ms(0), BusState::kErrorActive, 0);
  EXPECT_EQ(w.update(ms(1), BusState::kBusOff, 0), BusAction::kFault);
  EXPECT_EQ(w.update(ms(101), BusState::kBusOff, 0), BusAction::kAttemptRecovery);
  // Restarted into error-passive with traffic: still faulted, no stop, no more attempts.
  EXPECT_EQ(w.update(ms(102), BusState::kErrorPassive, 5), BusAction::kNone);
  EXPECT_EQ(w.update(ms(500), BusState::kErrorPassive, 5), BusAction::kNone);
  EXPECT_EQ(w.next_recovery_ns(), -1);
  EXPECT_EQ(w.update(ms(501), BusState::kErrorActive, 6), BusAction::kRecovered);
  EXPECT_EQ(w.update(ms(502), BusState::kErrorActive, 7), BusAction::kNone);
}

TEST(BusWatch, ControlledStopThenBusOffIsAFault) {
  BusWatch w;
  w.update(ms(0), BusState::kErrorActive, 0);
  EXPECT_EQ(w.update(ms(1), BusState::kErrorPassive, 1), BusAction::kControlledStop);
  EXPECT_EQ(w.update(ms(2), BusState::kBusOff, 2), BusAction::kFault);
  EXPECT_STREQ(w.reason(), "CAN bus-off: fault");
}

TEST(BusWatch, FirstUpdateAlreadyBusOffIsAFault) {
  BusWatch w;
  EXPECT_EQ(w.update(ms(5), BusState::kBusOff, 0), BusAction::kFault);
  EXPECT_EQ(w.next_recovery_ns(), ms(105));
}

TEST(BusWatch, RejectsBadConfigNamingTheField) {
  auto message = [](const BusWatchConfig& c) {
    try {
      BusWatch w(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message({0.0, 0.1, 5.0}).find("traffic_window_s"), std::string::npos);
  EXPECT_NE(message({0.02, -1.0, 5.0}).find("first_recovery_s"), std::string::npos);
  EXPECT_NE(message({0.02, 0.1, std::numeric_limits<double>::infinity()}).find("max_recovery_s"),
            std::string::npos);
  EXPECT_NE(message({0.02, 1.0, 0.5}).find("max_recovery_s"), std::string::npos);
  EXPECT_EQ(message({0.02, 0.5, 0.5}), "no exception");
}

TEST(BusWatch, UpdateDoesNotAllocate) {
  ASSERT_NE(rt::alloc_counter::coverage(), rt::alloc_counter::Coverage::kNone);
  BusWatch w;
  const rt::alloc_counter::Scope allocations;
  int actions = 0;
  for (int t = 0; t < 2000; ++t) {
    const BusState s = t < 500    ? BusState::kErrorActive
                       : t < 800  ? BusState::kErrorPassive
                       : t < 1500 ? BusState::kBusOff
                                  : BusState::kErrorActive;
    actions += w.update(ms(t), s, static_cast<std::uint64_t>(t)) != BusAction::kNone;
    actions += w.reason()[0] == '\0';
  }
  EXPECT_EQ(allocations.allocations(), 0u);
  // Stop at 500, fault at 800, attempts at 900 and 1100, recovered at 1500.
  EXPECT_EQ(actions, 5);
}

}  // namespace
}  // namespace antisway::core
