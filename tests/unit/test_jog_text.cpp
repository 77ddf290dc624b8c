// What `antiswayctl jog` prints and the socket's `jog` request: the keys to change for the
// operator's answer (the verdict's table by hand: the payload lags behind the real motion), both
// cases without it, a reversed encoder, and the request's errors naming the argument.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "daemon/ctl/jog_request.hpp"
#include "daemon/ctl/jog_text.hpp"

namespace antisway::ctl {
namespace {

JogStatus done_forward(double travel_m, double correlation) {
  JogStatus s;
  s.id = 2;
  s.phase.assign("done");
  s.reason.assign("done");
  s.drive_mode.assign("velocity");
  s.speed_mps = 0.05;
  s.distance_m = 0.05;
  s.elapsed_s = 1.7;
  s.travel_m = travel_m;
  s.mean_velocity_mps = travel_m > 0 ? 0.05 : -0.05;
  s.expected_sway_rad = 0.0129;
  s.sway_peak_rad = 0.0126;
  s.sway_correlation = correlation;
  s.theta_samples = 170;
  return s;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(JogText, OperatorSawItGoTheOtherWayAndTheSwayLaggedTheCommand) {
  // Moved backward for a forward command, the payload lagged the command, i.e. led the real
  // motion: both keys are wrong.
  JogStatus s = done_forward(0.0499, 0.95);
  s.invert_direction = true;
  const std::string t = jog_text(s, false);
  EXPECT_TRUE(has(t, "jog 2: done: done\n")) << t;
  EXPECT_TRUE(has(t, "-> agrees with the command's sign")) << t;
  EXPECT_TRUE(has(t, "-> the payload lagged behind the command")) << t;
  EXPECT_TRUE(has(t, "drive.scaling.invert_direction: change to false")) << t;
  EXPECT_TRUE(has(t, "inclinometer.invert_sign: change to true")) << t;
}

TEST(JogText, OperatorSawItGoAsToldAndTheSwayLagged) {
  const std::string t = jog_text(done_forward(0.0499, 0.95), true);
  EXPECT_TRUE(has(t, "drive.scaling.invert_direction: false is right")) << t;
  EXPECT_TRUE(has(t, "inclinometer.invert_sign: false is right")) << t;
}

TEST(JogText, WithoutTheOperatorsAnswerBothCasesArePrinted) {
  const std::string t = jog_text(done_forward(0.0499, -0.95), std::nullopt);
  EXPECT_TRUE(has(t,
                  "if the trolley went forward, as told:\n"
                  "    drive.scaling.invert_direction: false is right\n"
                  "    inclinometer.invert_sign: change to true\n"))
      << t;
  EXPECT_TRUE(has(t,
                  "if it went the other way:\n"
                  "    drive.scaling.invert_direction: change to true\n"
                  "    inclinometer.invert_sign: false is right\n"))
      << t;
}

TEST(JogText, ReversedEncoderSaysTheDrivesPolarityAndNoKeys) {
  const std::string t = jog_text(done_forward(-0.0499, 0.95), true);
  EXPECT_TRUE(has(t, "REVERSED against the command")) << t;
  EXPECT_TRUE(has(t, "0x607E")) << t;
  EXPECT_FALSE(has(t, "is right")) << t;
}

TEST(JogText, RefusedJogShowsItsReasonOnly) {
  JogStatus s;
  s.id = 5;
  s.phase.assign("refused");
  s.reason.assign("a travel button is pressed");
  s.speed_mps = -0.05;
  s.distance_m = 0.1;
  const std::string t = jog_text(s, std::nullopt);
  EXPECT_TRUE(has(t, "jog 5: refused: a travel button is pressed\n")) << t;
  EXPECT_TRUE(has(t, "0.100 m backward at 0.050 m/s")) << t;
  EXPECT_FALSE(has(t, "encoder")) << t;
  EXPECT_TRUE(jog_finished(s));
  s.phase.assign("moving");
  EXPECT_FALSE(jog_finished(s));
}

TEST(JogRequest, ParsesAxisSignedSpeedAndDistance) {
  const auto r = parse_jog_arguments("trolley -0.05   0.1", {});
  ASSERT_TRUE(std::holds_alternative<JogCommand>(r));
  EXPECT_EQ(std::get<JogCommand>(r).axis, "trolley");
  EXPECT_DOUBLE_EQ(std::get<JogCommand>(r).speed_mps, -0.05);
  EXPECT_DOUBLE_EQ(std::get<JogCommand>(r).distance_m, 0.1);
  EXPECT_TRUE(std::holds_alternative<JogCommand>(parse_jog_arguments("trolley +0.05 0.05", {})));
}

TEST(JogRequest, ErrorsNameTheArgument) {
  const auto error = [](std::string_view args) {
    const auto r = parse_jog_arguments(args, {0.25, 1.0});
    return std::holds_alternative<std::string>(r) ? std::get<std::string>(r) : std::string();
  };
  EXPECT_EQ(error("bridge 0.05 0.05"), "unknown axis 'bridge' (this daemon drives: trolley)");
  EXPECT_EQ(error("trolley fast 0.05"), "jog speed 'fast' is not a number");
  EXPECT_EQ(error("trolley 0.05 nan"), "jog distance 'nan' is not a number");
  EXPECT_EQ(error("trolley 0.3 0.05"), "the jog's |speed| must be above 0 and at most 0.25 m/s");
  EXPECT_EQ(error("trolley 0 0.05"), "the jog's |speed| must be above 0 and at most 0.25 m/s");
  EXPECT_EQ(error("trolley 0.05 1.5"), "the jog's distance must be above 0 and at most 1 m");
  EXPECT_TRUE(error("trolley 0.05").starts_with("jog needs AXIS SPEED_MPS DISTANCE_M"));
}

}  // namespace
}  // namespace antisway::ctl
