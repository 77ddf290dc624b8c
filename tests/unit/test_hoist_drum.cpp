// The hoist drum: rope length, rope speed and hook force from the drive's units, against numbers
// worked out by hand from the drum's geometry (4096 increments per motor revolution, gear 20,
// drum 0.2 m, 2 falls, rated torque 2000 mNm, 1.5 m of rope at increment 1000).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "drivers/devices/hoist_drum.hpp"

namespace antisway::drivers {
namespace {

HoistDrumConfig drum() {
  HoistDrumConfig c;
  c.increments_per_motor_revolution = 4096.0;
  c.gear_ratio = 20.0;
  c.drum_diameter_m = 0.2;
  c.reeving = 2;
  c.rated_torque_mnm = 2000.0;
  c.rope_length_at_reference_m = 1.5;
  c.reference_position_increments = 1000;
  return c;
}

// One drum revolution pays out pi * 0.2 m = 0.6283 m of rope, 0.3142 m of hook travel with two
// falls, and takes 20 * 4096 = 81 920 increments: 260 759.46 increments per metre of hook.
constexpr double kPerMetre = 81920.0 / (std::numbers::pi * 0.2 / 2.0);

TEST(HoistDrum, LengthFollowsTheEncoderFromTheReference) {
  const HoistDrum d(drum());
  EXPECT_NEAR(d.increments_per_metre(), 260759.46, 0.01);
  EXPECT_DOUBLE_EQ(d.rope_length_m(1000), 1.5);
  // One drum revolution out from the reference: 0.3142 m more rope to the hook.
  EXPECT_NEAR(d.rope_length_m(1000 + 81920), 1.5 + std::numbers::pi * 0.1, 1e-12);
  EXPECT_NEAR(d.rope_length_m(1000 - 81920), 1.5 - std::numbers::pi * 0.1, 1e-12);
  // 0.1 m/s of hook travel is 26 076 increments/s.
  EXPECT_NEAR(d.rope_speed_mps(26076), 26076.0 / kPerMetre, 1e-12);
  EXPECT_EQ(d.velocity_units(0.1).value, 26076);
  EXPECT_EQ(d.position_increments(2.5).value, 1000 + 260759);
}

TEST(HoistDrum, HookForceThroughGearDrumAndFalls) {
  const HoistDrum d(drum());
  // -1000 per mille (the holding sense): 2 Nm at the motor, 40 Nm at the drum, 400 N of rope
  // tension at its 0.1 m radius, 800 N on the hook with two falls.
  EXPECT_NEAR(d.hook_force_n(-1000), 800.0, 1e-9);
  EXPECT_NEAR(d.hook_force_n(500), -400.0, 1e-9);
}

TEST(HoistDrum, InvertedDirectionHoistsWithPositiveIncrements) {
  HoistDrumConfig c = drum();
  c.invert_direction = true;
  const HoistDrum d(c);
  EXPECT_NEAR(d.rope_length_m(1000 + 81920), 1.5 - std::numbers::pi * 0.1, 1e-12);
  EXPECT_EQ(d.velocity_units(0.1).value, -26076);
  EXPECT_NEAR(d.hook_force_n(1000), 800.0, 1e-9);
}

TEST(HoistDrum, GivenIncrementsPerMetreWin) {
  HoistDrumConfig c = drum();
  c.increments_per_metre = 100000.0;
  const HoistDrum d(c);
  EXPECT_DOUBLE_EQ(d.rope_length_m(1000 + 50000), 2.0);
}

TEST(HoistDrum, SetPointsSaturateAndNaNIsAnError) {
  const HoistDrum d(drum());
  EXPECT_EQ(d.velocity_units(1e6).status, ConversionStatus::kSaturated);
  EXPECT_EQ(d.velocity_units(std::numeric_limits<double>::quiet_NaN()).status,
            ConversionStatus::kNotANumber);
}

TEST(HoistDrum, BadGeometryIsNamed) {
  const auto message = [](auto change) {
    HoistDrumConfig c = drum();
    change(c);
    try {
      const HoistDrum d(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([](auto& c) { c.reeving = 0; }).find("reeving"), std::string::npos);
  EXPECT_NE(message([](auto& c) { c.drum_diameter_m = 0.0; }).find("drum_diameter_m"),
            std::string::npos);
  EXPECT_NE(message([](auto& c) {
              c.increments_per_motor_revolution = 0.0;
            }).find("give increments_per_metre"),
            std::string::npos);
  EXPECT_NE(message([](auto& c) { c.gear_efficiency = 1.5; }).find("gear_efficiency"),
            std::string::npos);
}

}  // namespace
}  // namespace antisway::drivers
