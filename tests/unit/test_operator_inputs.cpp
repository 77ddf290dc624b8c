// Operator buttons: debounce, active-low, both-at-once as none (paper's reference (6)), the
// CiA 401 digital-input PDO (0x183, 0x6000 sub 1 in byte 0), and GPIO's errors before a chip is
// touched. GPIO on a real chip (gpio-sim): tests/vcan/test_vcan_gpio_sim.cpp.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "drivers/devices/operator_inputs.hpp"

namespace antisway::drivers {
namespace {

TEST(OperatorInputs, BothAtOnceReadsAsNone) {
  EXPECT_EQ(combine_buttons(true, false), (ButtonState{true, false}));
  EXPECT_EQ(combine_buttons(false, true), (ButtonState{false, true}));
  EXPECT_EQ(combine_buttons(true, true), (ButtonState{}));
  EXPECT_EQ(direction(combine_buttons(true, false)), 1);
  EXPECT_EQ(direction(combine_buttons(false, true)), -1);
  EXPECT_EQ(direction(combine_buttons(true, true)), 0);
  EXPECT_EQ(direction(combine_buttons(false, false)), 0);
}

TEST(Debouncer, ChangesAfterNConsecutiveSamples) {
  Debouncer d(3);
  EXPECT_FALSE(d.update(true));
  EXPECT_FALSE(d.update(true));
  EXPECT_TRUE(d.update(true));  // third agreeing sample
  EXPECT_TRUE(d.update(false));
  EXPECT_TRUE(d.update(true));  // bounce restarts the count
  EXPECT_TRUE(d.update(false));
  EXPECT_TRUE(d.update(false));
  EXPECT_FALSE(d.update(false));
}

TEST(Debouncer, OneSampleIsImmediateAndZeroIsRejected) {
  Debouncer d(1);
  EXPECT_TRUE(d.update(true));
  EXPECT_FALSE(d.update(false));
  EXPECT_THROW(Debouncer{0}, std::invalid_argument);
}

TEST(ButtonDecoder, ActiveLowInvertsLevels) {
  ButtonDecoder dec(1, true);
  EXPECT_EQ(dec.update(true, true), (ButtonState{}));  // both lines high = released
  EXPECT_EQ(dec.update(false, true), (ButtonState{true, false}));
  EXPECT_EQ(dec.update(false, false), (ButtonState{}));  // both pressed = none
}

TEST(ButtonDecoder, DebouncesEachButtonBeforeCombining) {
  ButtonDecoder dec(2, false);
  EXPECT_EQ(dec.update(true, false), (ButtonState{}));
  EXPECT_EQ(dec.update(true, true), (ButtonState{true, false}));  // backward not yet debounced
  EXPECT_EQ(dec.update(true, true), (ButtonState{}));             // now both: none
}

CanFrame inputs(std::uint8_t byte0, std::uint8_t len = 1) {
  CanFrame f;
  f.id = 0x183;
  f.len = len;
  f.data[0] = byte0;
  return f;
}

TEST(Cia401Inputs, ConfiguredBitsOfTheDigitalInputs) {
  Cia401InputsConfig c;
  c.forward_bit = 2;
  c.backward_bit = 5;
  c.debounce_samples = 1;
  Cia401Inputs in(c);
  EXPECT_EQ(in.tpdo1_cob_id(), 0x183u);
  EXPECT_EQ(in.update(0), (ButtonState{}));
  EXPECT_EQ(in.health(), InputHealth::kNoData);
  EXPECT_EQ(in.on_frame(inputs(0x04), 10), InputFrameStatus::kSample);  // bit 2
  EXPECT_EQ(in.update(10), (ButtonState{true, false}));
  EXPECT_EQ(in.health(), InputHealth::kOk);
  in.on_frame(inputs(0x20 | 0x01), 20);  // bit 5 (and an unrelated bit 0)
  EXPECT_EQ(in.update(20), (ButtonState{false, true}));
  in.on_frame(inputs(0x24), 30);  // both
  EXPECT_EQ(in.update(30), (ButtonState{}));
}

TEST(Cia401Inputs, ActiveLowAndDebounceOverPdoSamples) {
  Cia401InputsConfig c;
  c.forward_bit = 0;
  c.backward_bit = 1;
  c.active_low = true;
  c.debounce_samples = 3;
  Cia401Inputs in(c);
  in.on_frame(inputs(0xFF), 1);  // all high = released
  EXPECT_EQ(in.update(1), (ButtonState{}));
  in.on_frame(inputs(0xFE), 2);  // forward low = pressed, sample 1
  in.on_frame(inputs(0xFE), 3);
  EXPECT_EQ(in.update(3), (ButtonState{}));
  in.on_frame(inputs(0xFE), 4);
  EXPECT_EQ(in.update(4), (ButtonState{true, false}));
}

TEST(Cia401Inputs, BitsBeyondByteZeroNeedALongerFrame) {
  Cia401InputsConfig c;
  c.forward_bit = 9;  // byte 1 bit 1 (0x6000 sub 2)
  c.backward_bit = 0;
  c.debounce_samples = 1;
  Cia401Inputs in(c);
  EXPECT_EQ(in.on_frame(inputs(0x00, 1), 1), InputFrameStatus::kMalformed);
  CanFrame f = inputs(0x00, 2);
  f.data[1] = 0x02;
  EXPECT_EQ(in.on_frame(f, 2), InputFrameStatus::kSample);
  EXPECT_EQ(in.update(2), (ButtonState{true, false}));
  EXPECT_EQ(in.malformed_frames(), 1u);
}

// With a hoist, bits 2 and 3 (the defaults of hoist.up_bit / down_bit) are its own pair: each
// debounced, both at once read as neither, independent of the travel pair on bits 0 and 1.
TEST(Cia401Inputs, HoistButtonsAreTheirOwnPair) {
  Cia401InputsConfig c;
  c.hoist_buttons = true;
  c.debounce_samples = 2;
  Cia401Inputs in(c);
  const auto state = [](bool f, bool b, bool up, bool down) {
    ButtonState s;
    s.forward = f;
    s.backward = b;
    s.hoist_up = up;
    s.hoist_down = down;
    return s;
  };
  in.on_frame(inputs(0x05), 1);  // forward (bit 0) and up (bit 2): first sample
  EXPECT_EQ(in.update(1), state(false, false, false, false));
  in.on_frame(inputs(0x05), 2);
  EXPECT_EQ(in.update(2), state(true, false, true, false));
  EXPECT_EQ(hoist_direction(in.update(2)), 1);
  EXPECT_EQ(direction(in.update(2)), 1);
  in.on_frame(inputs(0x0D), 3);  // down pressed too (bit 3): both, after its debounce
  in.on_frame(inputs(0x0D), 4);
  EXPECT_EQ(in.update(4), state(true, false, false, false));
  EXPECT_TRUE(in.both_hoist_pressed());
  EXPECT_FALSE(in.both_pressed());
  in.on_frame(inputs(0x08), 5);  // down alone
  in.on_frame(inputs(0x08), 6);
  EXPECT_EQ(in.update(6), state(false, false, false, true));
  EXPECT_EQ(hoist_direction(in.update(6)), -1);
}

TEST(Cia401Inputs, WithoutAHoistItsBitsAreIgnored) {
  Cia401InputsConfig c;
  c.debounce_samples = 1;
  Cia401Inputs in(c);
  in.on_frame(inputs(0x0C), 1);
  EXPECT_EQ(in.update(1), (ButtonState{}));
}

TEST(Cia401Inputs, HoistBitsMustBeTheirOwn) {
  Cia401InputsConfig c;
  c.hoist_buttons = true;
  c.hoist_up_bit = 1;  // the backward button's
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
  c.hoist_up_bit = 3;  // the same as down
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
  c.hoist_up_bit = 64;
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
  c.hoist_up_bit = 9;  // byte 1: a one-byte PDO is too short
  Cia401Inputs in(c);
  EXPECT_EQ(in.on_frame(inputs(0x00, 1), 1), InputFrameStatus::kMalformed);
}

TEST(Cia401Inputs, StaleInputsReadReleased) {
  Cia401InputsConfig c;
  c.debounce_samples = 1;
  c.stale_after_ns = 100;
  Cia401Inputs in(c);
  in.on_frame(inputs(0x01), 1000);
  EXPECT_EQ(in.update(1100), (ButtonState{true, false}));
  EXPECT_EQ(in.update(1101), (ButtonState{}));
  EXPECT_EQ(in.health(), InputHealth::kStale);
}

TEST(Cia401Inputs, AStalledMasterDoesNotReleaseTheButtonsWhenTheSyncPeriodIsGiven) {
  Cia401InputsConfig c;
  c.debounce_samples = 1;
  c.stale_after_ns = 100'000'000;
  c.sync_period_ns = 1'000'000;
  Cia401Inputs in(c);
  in.sync_sent();
  in.on_frame(inputs(0x01), 1'000'000);
  EXPECT_EQ(in.update(300'000'000), (ButtonState{true, false}));  // no SYNC in 299 ms
  for (int k = 0; k < 100; ++k) in.sync_sent();
  EXPECT_EQ(in.update(400'000'000), (ButtonState{true, false}));
  in.sync_sent();
  EXPECT_EQ(in.update(401'000'000), (ButtonState{}));
  EXPECT_EQ(in.health(), InputHealth::kStale);
}

TEST(Cia401Inputs, ForeignFramesAndBadConfiguration) {
  Cia401Inputs in(Cia401InputsConfig{});
  CanFrame f = inputs(0x01);
  f.id = 0x184;
  EXPECT_EQ(in.on_frame(f, 1), InputFrameStatus::kNotForThisDevice);
  Cia401InputsConfig c;
  c.backward_bit = c.forward_bit;
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
  c = {};
  c.forward_bit = 64;
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
  c = {};
  c.debounce_samples = 0;
  EXPECT_THROW(Cia401Inputs{c}, std::invalid_argument);
}

TEST(GpioInputs, MissingChipGivesAClearError) {
  GpioInputsConfig c;
  c.chip = "gpiochip-antisway-does-not-exist";
  try {
    GpioInputs g(c);
    FAIL() << "opened a chip that does not exist";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot open chip 'gpiochip-antisway-does-not-exist'"), std::string::npos)
        << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

TEST(GpioInputs, OneLineForBothButtonsIsRejectedBeforeAnyChipIsOpened) {
  GpioInputsConfig c;
  c.chip = "gpiochip-antisway-does-not-exist";  // not opened: the configuration fails first
  c.forward_line = 4;
  c.backward_line = 4;
  try {
    GpioInputs g(c);
    FAIL() << "accepted the same line for both buttons";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("forward and backward use the same line 4 of chip "
                        "'gpiochip-antisway-does-not-exist'"),
              std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace antisway::drivers
