// CiA 402 statusword decoding and controlword sequencing against the state table of
// IEC 61800-7-201 / CiA 402 part 2 (masks 0x4F / 0x6F) and its transition commands.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "drivers/devices/cia402_state.hpp"

namespace antisway::drivers::cia402 {
namespace {

using Progress = EnableSequencer::Progress;

TEST(Cia402State, DecodesEveryStateOfTheTable) {
  // Patterns straight from the table: xxxx xxxx x0xx 0000 = Not ready to switch on, etc.
  EXPECT_EQ(decode_state(0x0000), State::kNotReadyToSwitchOn);
  EXPECT_EQ(decode_state(0x0040), State::kSwitchOnDisabled);
  EXPECT_EQ(decode_state(0x0021), State::kReadyToSwitchOn);
  EXPECT_EQ(decode_state(0x0023), State::kSwitchedOn);
  EXPECT_EQ(decode_state(0x0027), State::kOperationEnabled);
  EXPECT_EQ(decode_state(0x0007), State::kQuickStopActive);
  EXPECT_EQ(decode_state(0x000F), State::kFaultReactionActive);
  EXPECT_EQ(decode_state(0x0008), State::kFault);
}

TEST(Cia402State, IgnoresBitsOutsideTheMasks) {
  // Voltage enabled (4), warning (7), remote (9), target reached (10) and the manufacturer bits
  // do not change the state; bit 5 is outside the 0x4F mask of Switch on disabled and Fault.
  EXPECT_EQ(decode_state(0x0637), State::kOperationEnabled);  // 0x27 + voltage, remote, target
  EXPECT_EQ(decode_state(0xF6B1), State::kReadyToSwitchOn);   // 0x21 | 0x10 | 0x80 | 0xF600
  EXPECT_EQ(decode_state(0x0060), State::kSwitchOnDisabled);  // bit 5 set
  EXPECT_EQ(decode_state(0x0250), State::kSwitchOnDisabled);
  EXPECT_EQ(decode_state(0x0028), State::kFault);
  EXPECT_EQ(decode_state(0x0218), State::kFault);
  EXPECT_EQ(decode_state(0x002F), State::kFaultReactionActive);
  EXPECT_EQ(decode_state(0x0010), State::kNotReadyToSwitchOn);
}

TEST(Cia402State, UndefinedPatternsAreUnknown) {
  EXPECT_EQ(decode_state(0x0001), State::kUnknown);  // ready without quick stop bit
  EXPECT_EQ(decode_state(0x0041), State::kUnknown);  // switch on disabled with ready set
  EXPECT_EQ(decode_state(0x0025), State::kUnknown);
  EXPECT_STREQ(to_string(State::kOperationEnabled), "Operation enabled");
}

TEST(Cia402State, TransitionCommandsHaveTheSpecValues) {
  EXPECT_EQ(controlword::kShutdown, 0x06);
  EXPECT_EQ(controlword::kSwitchOn, 0x07);
  EXPECT_EQ(controlword::kEnableOperation, 0x0F);
  EXPECT_EQ(controlword::kDisableVoltage, 0x00);
  EXPECT_EQ(controlword::kQuickStop, 0x02);
  EXPECT_EQ(controlword::kDisableOperation, 0x07);
  EXPECT_EQ(controlword::kFaultReset, 0x80);
  EXPECT_EQ(controlword::kHaltBit, 0x100);
  EXPECT_EQ(with_halt(0x0F, true), 0x10F);
  EXPECT_EQ(with_halt(0x10F, false), 0x0F);
}

constexpr std::int64_t kMs = 1'000'000;

TEST(Cia402Sequencer, WalksFromSwitchOnDisabledToOperationEnabled) {
  EnableSequencer s;
  // Transition 2 (shutdown), 3 (switch on), 4 (enable operation).
  auto a = s.next(0, 0x0250);
  EXPECT_EQ(a.controlword, 0x06);
  EXPECT_EQ(a.progress, Progress::kInProgress);
  EXPECT_EQ(s.next(1 * kMs, 0x0231).controlword, 0x07);
  EXPECT_EQ(s.next(2 * kMs, 0x0233).controlword, 0x0F);
  auto d = s.next(3 * kMs, 0x0237);
  EXPECT_EQ(d.controlword, 0x0F);
  EXPECT_EQ(d.state, State::kOperationEnabled);
  EXPECT_EQ(d.progress, Progress::kOperationEnabled);
}

TEST(Cia402Sequencer, NothingButDisableVoltageBeforeTheFirstStatusword) {
  EnableSequencer s;
  const auto a = s.next(0, std::nullopt);
  EXPECT_EQ(a.controlword, 0x00);
  EXPECT_EQ(a.progress, Progress::kInProgress);
  EXPECT_EQ(s.next(kMs, std::nullopt).controlword, 0x00);
  EXPECT_EQ(s.next(2 * kMs, 0x0250).controlword, 0x06);
  // A step without news keeps to the statusword last seen.
  EXPECT_EQ(s.next(3 * kMs, std::nullopt).controlword, 0x06);
}

TEST(Cia402Sequencer, NotReadyAndQuickStopSendDisableVoltage) {
  EnableSequencer s;
  EXPECT_EQ(s.next(0, 0x0000).controlword, 0x00);
  // Quick stop active -> transition 12 (disable voltage) to Switch on disabled.
  EXPECT_EQ(s.next(kMs, 0x0217).controlword, 0x00);
  EXPECT_EQ(s.next(2 * kMs, 0x0250).controlword, 0x06);
}

TEST(Cia402Sequencer, FaultResetIsARisingEdgeOfBit7) {
  EnableSequencer s;  // bit 7 low at least 10 ms before the edge
  EXPECT_EQ(s.next(0, 0x0237).controlword, 0x0F);
  EXPECT_EQ(s.next(5 * kMs, 0x021F).controlword, 0x00);  // fault reaction: bit 7 kept low
  // In Fault: bit 7 has been low since the enable operation at 0 ms, 10 ms ago: the edge at once.
  EXPECT_EQ(s.next(10 * kMs, 0x0218).controlword, 0x80);
  EXPECT_EQ(s.fault_resets_sent(), 1u);
  // Held high while the drive still shows Fault.
  EXPECT_EQ(s.next(11 * kMs, 0x0218).controlword, 0x80);
  // Reset accepted: Switch on disabled; bit 7 goes low again with the shutdown command.
  EXPECT_EQ(s.next(12 * kMs, 0x0250).controlword, 0x06);
  EXPECT_EQ(s.fault_resets_sent(), 1u);
}

TEST(Cia402Sequencer, AFaultAtStartGetsBit7LowForTheLowTimeFirst) {
  EnableSequencer s;
  EXPECT_EQ(s.next(0, 0x0218).controlword, 0x00);
  EXPECT_EQ(s.next(9 * kMs, 0x0218).controlword, 0x00);
  EXPECT_EQ(s.next(10 * kMs, 0x0218).controlword, 0x80);
}

TEST(Cia402Sequencer, HaltBitRidesOnEveryCommand) {
  EnableSequencer s;
  s.set_halt(true);
  EXPECT_EQ(s.next(0, 0x0040).controlword, 0x106);
  EXPECT_EQ(s.next(kMs, 0x0027).controlword, 0x10F);
  s.set_halt(false);
  EXPECT_EQ(s.next(2 * kMs, 0x0027).controlword, 0x0F);
}

TEST(Cia402Sequencer, RejectsTimesThatAreNotPositiveNamingThem) {
  for (double EnableSequencer::Options::*field :
       {&EnableSequencer::Options::step_timeout_s, &EnableSequencer::Options::sequence_timeout_s,
        &EnableSequencer::Options::fault_reset_low_s,
        &EnableSequencer::Options::fault_reset_timeout_s}) {
    EnableSequencer::Options o;
    o.*field = 0.0;
    EXPECT_THROW(EnableSequencer{o}, std::invalid_argument);
  }
  EnableSequencer::Options o;
  o.fault_reset_timeout_s = -1.0;
  try {
    EnableSequencer{o};
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fault_reset_timeout_s"), std::string::npos) << e.what();
  }
  o = {};
  o.max_fault_resets = 0;
  EXPECT_THROW(EnableSequencer{o}, std::invalid_argument);
}

TEST(Cia402Sequencer, StatuswordTextNamesTheStateByTheDriversWords) {
  char out[80];
  format_statusword(out, sizeof out, 0x0231);
  EXPECT_STREQ(out, "last statusword 0x0231 'Ready to switch on'");
  format_statusword(out, sizeof out, 0x1637);
  EXPECT_STREQ(out, "last statusword 0x1637 'Operation enabled'");
  format_statusword(out, sizeof out, std::nullopt);
  EXPECT_STREQ(out, "no statusword received");
}

// A drive on a hand-written CiA 402 state table (IEC 61800-7-201, fig. "power drive system":
// transitions 2, 3, 4, 3+4, 7, 9, 10, 12, 15) that follows each controlword `delay_ns` after the
// sequencer sent it; with `answers` false it follows none. The statusword the sequencer reads at
// time t is the drive's after every command sent at or before t - delay (sent strictly before t)
// took effect. Statuswords as the table gives them, with voltage enabled (bit 4) and remote (9).
class ScriptedDrive {
 public:
  enum class S { kSwitchOnDisabled, kReady, kSwitchedOn, kEnabled, kFault };
  ScriptedDrive(std::int64_t delay_ns, S initial, bool answers = true)
      : delay_ns_(delay_ns), state_(initial), answers_(answers) {}

  std::uint16_t statusword(std::int64_t now_ns) {
    while (next_ < sent_.size() && sent_[next_].first + delay_ns_ <= now_ns &&
           sent_[next_].first < now_ns) {
      follow(sent_[next_++].second);
    }
    switch (state_) {
      case S::kSwitchOnDisabled:
        return 0x0250;
      case S::kReady:
        return 0x0231;
      case S::kSwitchedOn:
        return 0x0233;
      case S::kEnabled:
        return 0x0237;
      case S::kFault:
        return 0x0218;
    }
    return 0;
  }
  void sent(std::int64_t now_ns, std::uint16_t cw) { sent_.emplace_back(now_ns, cw); }
  // The fault stays however often it is reset (a cause that persists).
  void keep_fault() { fault_persists_ = true; }
  unsigned reset_edges_seen() const { return edges_; }

 private:
  void follow(std::uint16_t cw) {
    const bool edge = (cw & 0x80) && !(previous_ & 0x80);
    previous_ = cw;
    if (!answers_) return;
    if (state_ == S::kFault) {
      if (edge) {
        ++edges_;
        if (!fault_persists_) state_ = S::kSwitchOnDisabled;  // 15
      }
      return;
    }
    if (cw & 0x80) return;  // bit 7 set: no device control command
    const bool disable_voltage = !(cw & 0x02);
    if (disable_voltage) {
      state_ = S::kSwitchOnDisabled;  // 7, 9, 10
    } else if ((cw & 0x07) == 0x06) {
      state_ = S::kReady;  // 2, 6, 8
    } else if ((cw & 0x0F) == 0x07 && state_ == S::kReady) {
      state_ = S::kSwitchedOn;  // 3
    } else if ((cw & 0x0F) == 0x0F && (state_ == S::kReady || state_ == S::kSwitchedOn)) {
      state_ = S::kEnabled;  // 4, 3 + 4
    }
  }

  std::int64_t delay_ns_;
  S state_;
  bool answers_;
  bool fault_persists_ = false;
  std::vector<std::pair<std::int64_t, std::uint16_t>> sent_;
  std::size_t next_ = 0;
  std::uint16_t previous_ = 0;
  unsigned edges_ = 0;
};

struct Outcome {
  Progress progress = Progress::kInProgress;
  std::int64_t at_ns = -1;  // the step that reported it
  std::string text;         // format_failure's, when it failed
  std::vector<std::pair<std::int64_t, std::uint16_t>> sent;
};

// The sequencer stepped every `tick_ns` from t = 0 against `drive` until it is done or failed
// (at most 10 s).
Outcome run(EnableSequencer& s, ScriptedDrive& drive, std::int64_t tick_ns) {
  Outcome o;
  for (std::int64_t t = 0; t <= 10'000 * kMs; t += tick_ns) {
    const auto step = s.next(t, drive.statusword(t));
    drive.sent(t, step.controlword);
    o.sent.emplace_back(t, step.controlword);
    if (step.progress != Progress::kInProgress) {
      o.progress = step.progress;
      o.at_ns = t;
      break;
    }
  }
  if (o.progress == Progress::kFailed) {
    char text[160];
    format_failure(text, sizeof text, s.failure(), s.options().max_fault_resets);
    o.text = text;
  }
  return o;
}

using S = ScriptedDrive::S;

// A drive that answers 300 ms late: the three transitions take 300 ms each, at 1 ms ticks and at
// 10 ms ticks alike (the old sequencer counted cycles: its fault reset gave up after 39 cycles).
TEST(Cia402Sequencer, ALateDriveEnablesAtTheSameTimeAt1msAnd10msTicks) {
  for (const std::int64_t tick : {1 * kMs, 10 * kMs}) {
    EnableSequencer s;
    ScriptedDrive drive(300 * kMs, S::kSwitchOnDisabled);
    const Outcome o = run(s, drive, tick);
    EXPECT_EQ(o.progress, Progress::kOperationEnabled) << tick << ": " << o.text;
    EXPECT_EQ(o.at_ns, 900 * kMs) << tick;
  }
}

// A delay that is not a whole number of 10 ms ticks: each step waits for the first tick after the
// drive's answer, so a step ends at most one tick later at 10 ms than at 1 ms (the answer to the
// command sent at t comes at t + 305 ms).
TEST(Cia402Sequencer, AnAnswerBetweenTicksEndsEachStepWithinOneTick) {
  EnableSequencer s1, s10;
  ScriptedDrive d1(305 * kMs, S::kSwitchOnDisabled), d10(305 * kMs, S::kSwitchOnDisabled);
  const Outcome a = run(s1, d1, 1 * kMs), b = run(s10, d10, 10 * kMs);
  ASSERT_EQ(a.progress, Progress::kOperationEnabled) << a.text;
  ASSERT_EQ(b.progress, Progress::kOperationEnabled) << b.text;
  EXPECT_EQ(a.at_ns, 3 * 305 * kMs);
  EXPECT_EQ(b.at_ns, 3 * 310 * kMs);  // 305 ms rounded up to the next 10 ms tick, three times
}

// A drive in Fault that answers 300 ms late: bit 7 is held high until its statusword leaves Fault
// (310 ms after the edge at 10 ms), then the enable steps, 300 ms each.
TEST(Cia402Sequencer, ALateDriveIsResetOutOfFaultAtBothTickRates) {
  for (const std::int64_t tick : {1 * kMs, 10 * kMs}) {
    EnableSequencer s;
    ScriptedDrive drive(300 * kMs, S::kFault);
    const Outcome o = run(s, drive, tick);
    EXPECT_EQ(o.progress, Progress::kOperationEnabled) << tick << ": " << o.text;
    EXPECT_EQ(o.at_ns, 1210 * kMs) << tick;
    EXPECT_EQ(drive.reset_edges_seen(), 1u);
    EXPECT_EQ(s.fault_resets_sent(), 0u);  // forgotten once enabled
    // Bit 7: low from 0, high from 10 ms until the tick that saw Switch on disabled (310 ms).
    for (const auto& [t, cw] : o.sent) {
      const bool high = (cw & 0x80) != 0;
      EXPECT_EQ(high, t >= 10 * kMs && t < 310 * kMs) << "t " << t / kMs << " ms, tick " << tick;
    }
  }
}

TEST(Cia402Sequencer, ANeverAnsweringDriveFailsAtTheStepTimeoutNamingTheStep) {
  for (const std::int64_t tick : {1 * kMs, 10 * kMs}) {
    EnableSequencer::Options opt;
    opt.step_timeout_s = 0.5;
    EnableSequencer s(opt);
    ScriptedDrive drive(0, S::kSwitchOnDisabled, false);
    const Outcome o = run(s, drive, tick);
    EXPECT_EQ(o.progress, Progress::kFailed);
    EXPECT_EQ(o.at_ns, 500 * kMs) << tick;
    EXPECT_EQ(o.text,
              "drive did not reach 'Ready to switch on' within 0.5 s (last statusword 0x0250 "
              "'Switch on disabled')");
    EXPECT_EQ(o.sent.back().second, 0x00) << "disable voltage once failed";
  }
}

// A drive that takes the shutdown but never the switch on: the step it stuck in is named.
TEST(Cia402Sequencer, ADriveStuckHalfwayNamesTheStateItDidNotReach) {
  EnableSequencer::Options opt;
  opt.step_timeout_s = 0.5;
  EnableSequencer s(opt);
  std::int64_t t = 0;
  s.next(t, 0x0250);
  Progress p = Progress::kInProgress;
  while (p == Progress::kInProgress && t < 2000 * kMs) {
    t += kMs;
    p = s.next(t, 0x0231).progress;
  }
  EXPECT_EQ(p, Progress::kFailed);
  EXPECT_EQ(t, 501 * kMs);  // Ready to switch on first seen at 1 ms
  char text[160];
  format_failure(text, sizeof text, s.failure(), 3);
  EXPECT_STREQ(text,
               "drive did not reach 'Switched on' within 0.5 s (last statusword 0x0231 'Ready to "
               "switch on')");
  // Latched until reset(): disable voltage, failed, whatever the drive shows now.
  const auto after = s.next(t + kMs, 0x0233);
  EXPECT_EQ(after.controlword, 0x00);
  EXPECT_EQ(after.progress, Progress::kFailed);
  s.reset();
  EXPECT_EQ(s.next(t + 2 * kMs, 0x0233).controlword, 0x0F);
}

// A fault that stays: three edges, each high for the 0.5 s the drive has to leave Fault, low for
// 10 ms between them; failure when the third one's time is up, at the same time at both tick
// rates: edges at 10, 520 and 1030 ms, the failure at 1530 ms.
TEST(Cia402Sequencer, APersistingFaultFailsAfterItsResetsAtBothTickRates) {
  for (const std::int64_t tick : {1 * kMs, 10 * kMs}) {
    EnableSequencer s;
    ScriptedDrive drive(0, S::kFault);
    drive.keep_fault();
    const Outcome o = run(s, drive, tick);
    EXPECT_EQ(o.progress, Progress::kFailed);
    EXPECT_EQ(o.at_ns, 1530 * kMs) << tick;
    EXPECT_EQ(o.text,
              "drive did not leave 'Fault' within 0.5 s of fault reset 3 of 3 (last statusword "
              "0x0218 'Fault')");
    std::vector<std::int64_t> rising;
    std::uint16_t previous = 0;
    for (const auto& [t, cw] : o.sent) {
      if ((cw & 0x80) && !(previous & 0x80)) rising.push_back(t / kMs);
      previous = cw;
    }
    EXPECT_EQ(rising, (std::vector<std::int64_t>{10, 520, 1030})) << tick;
    EXPECT_EQ(drive.reset_edges_seen(), 3u);
  }
}

// A drive that falls back from Ready to switch on to Switch on disabled after 200 ms, again and
// again: no step times out, the whole sequence does.
TEST(Cia402Sequencer, ABouncingDriveFailsAtTheSequenceTimeout) {
  EnableSequencer s;  // steps 1 s, the whole 2 s
  Progress p = Progress::kInProgress;
  std::int64_t t = 0;
  for (; p == Progress::kInProgress && t <= 5000 * kMs; t += kMs) {
    const bool ready = (t / (200 * kMs)) % 2 == 1;
    p = s.next(t, ready ? 0x0231 : 0x0250).progress;
  }
  EXPECT_EQ(p, Progress::kFailed);
  EXPECT_EQ(t - kMs, 2000 * kMs);
  char text[160];
  format_failure(text, sizeof text, s.failure(), 3);
  EXPECT_STREQ(text,
               "drive did not reach 'Operation enabled' within 2 s (last statusword 0x0250 'Switch "
               "on disabled')");
}

TEST(Cia402Sequencer, NoStatuswordAtAllFailsAtTheSequenceTimeout) {
  EnableSequencer s;
  Progress p = Progress::kInProgress;
  std::int64_t t = 0;
  for (; p == Progress::kInProgress && t <= 5000 * kMs; t += 10 * kMs) {
    p = s.next(t, std::nullopt).progress;
  }
  EXPECT_EQ(t - 10 * kMs, 2000 * kMs);
  char text[160];
  format_failure(text, sizeof text, s.failure(), 3);
  EXPECT_STREQ(text, "drive did not reach 'Operation enabled' within 2 s (no statusword received)");
}

TEST(Cia402Mode, AlreadyInRequestedModeNeedsNoChange) {
  EXPECT_FALSE(mode_change_needed(10, 10));
  EXPECT_TRUE(mode_change_needed(10, 9));
  EXPECT_EQ(controlword_before_mode_change(0x010F, {true}), 0x000F);
  EXPECT_EQ(controlword_before_mode_change(0x010F, {false}), 0x010F);
}

}  // namespace
}  // namespace antisway::drivers::cia402
