// CiA 402 statusword decoding and controlword sequencing against the state table of
// IEC 61800-7-201 / CiA 402 part 2 (masks 0x4F / 0x6F) and its transition commands.
#include <gtest/gtest.h>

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

TEST(Cia402Sequencer, WalksFromSwitchOnDisabledToOperationEnabled) {
  EnableSequencer s;
  // Transition 2 (shutdown), 3 (switch on), 4 (enable operation).
  auto a = s.next(0x0250);
  EXPECT_EQ(a.controlword, 0x06);
  EXPECT_EQ(a.progress, Progress::kInProgress);
  EXPECT_EQ(s.next(0x0231).controlword, 0x07);
  EXPECT_EQ(s.next(0x0233).controlword, 0x0F);
  auto d = s.next(0x0237);
  EXPECT_EQ(d.controlword, 0x0F);
  EXPECT_EQ(d.state, State::kOperationEnabled);
  EXPECT_EQ(d.progress, Progress::kOperationEnabled);
}

TEST(Cia402Sequencer, NotReadyAndQuickStopSendDisableVoltage) {
  EnableSequencer s;
  EXPECT_EQ(s.next(0x0000).controlword, 0x00);
  // Quick stop active -> transition 12 (disable voltage) to Switch on disabled.
  EXPECT_EQ(s.next(0x0217).controlword, 0x00);
  EXPECT_EQ(s.next(0x0250).controlword, 0x06);
}

TEST(Cia402Sequencer, FaultResetIsARisingEdgeOfBit7) {
  EnableSequencer s;  // low 1 cycle, high 10 cycles, 3 attempts
  EXPECT_EQ(s.next(0x0237).controlword, 0x0F);
  EXPECT_EQ(s.next(0x021F).controlword, 0x00);  // fault reaction: bit 7 kept low
  // In Fault: bit 7 was already low for a cycle, so the reset edge comes at once.
  EXPECT_EQ(s.next(0x0218).controlword, 0x80);
  EXPECT_EQ(s.fault_resets_sent(), 1u);
  // Reset accepted: Switch on disabled; bit 7 goes low again with the shutdown command.
  EXPECT_EQ(s.next(0x0250).controlword, 0x06);
}

TEST(Cia402Sequencer, FaultFromEnabledGetsLowCycleBeforeEdge) {
  EnableSequencer s;
  EXPECT_EQ(s.next(0x0218).controlword, 0x00);
  EXPECT_EQ(s.next(0x0218).controlword, 0x80);
}

TEST(Cia402Sequencer, PersistentFaultGivesUpAfterConfiguredEdges) {
  EnableSequencer::Options o;
  o.max_fault_resets = 2;
  o.fault_reset_low_cycles = 1;
  o.fault_reset_high_cycles = 2;
  EnableSequencer s(o);
  std::vector<std::uint16_t> cws;
  Progress last = Progress::kInProgress;
  for (int i = 0; i < 9; ++i) {
    const auto step = s.next(0x0008);
    cws.push_back(step.controlword);
    last = step.progress;
  }
  // low, high x2 (edge 1), low, high x2 (edge 2), then 0 for good.
  const std::vector<std::uint16_t> expected{0x00, 0x80, 0x80, 0x00, 0x80, 0x80, 0x00, 0x00, 0x00};
  EXPECT_EQ(cws, expected);
  EXPECT_EQ(s.fault_resets_sent(), 2u);
  EXPECT_EQ(last, Progress::kFaultPersists);
  int rising_edges = 0;
  for (std::size_t i = 1; i < cws.size(); ++i) {
    if (!(cws[i - 1] & 0x80) && (cws[i] & 0x80)) ++rising_edges;
  }
  EXPECT_EQ(rising_edges, 2);
  s.reset();
  EXPECT_EQ(s.next(0x0008).controlword, 0x00);
  EXPECT_EQ(s.next(0x0008).controlword, 0x80);
}

TEST(Cia402Sequencer, HaltBitRidesOnEveryCommand) {
  EnableSequencer s;
  s.set_halt(true);
  EXPECT_EQ(s.next(0x0040).controlword, 0x106);
  EXPECT_EQ(s.next(0x0027).controlword, 0x10F);
  s.set_halt(false);
  EXPECT_EQ(s.next(0x0027).controlword, 0x0F);
}

TEST(Cia402Sequencer, RejectsZeroCycleCounts) {
  EnableSequencer::Options o;
  o.fault_reset_high_cycles = 0;
  EXPECT_THROW(EnableSequencer{o}, std::invalid_argument);
}

TEST(Cia402Mode, AlreadyInRequestedModeNeedsNoChange) {
  EXPECT_FALSE(mode_change_needed(10, 10));
  EXPECT_TRUE(mode_change_needed(10, 9));
  EXPECT_EQ(controlword_before_mode_change(0x010F, {true}), 0x000F);
  EXPECT_EQ(controlword_before_mode_change(0x010F, {false}), 0x010F);
}

}  // namespace
}  // namespace antisway::drivers::cia402
