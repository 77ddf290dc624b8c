#pragma once
// What the bring-up jog (JogSession) reports, and what that means for the configuration's signs:
// plain data and inline rules, so that antiswayctl reads them without the daemon's libraries.

#include <cmath>
#include <cstdint>
#include <optional>

namespace antisway::core {

enum class JogPhase : std::uint8_t { kNone, kMoving, kSettling, kDone, kAborted, kRefused };
inline const char* to_string(JogPhase phase) {
  switch (phase) {
    case JogPhase::kNone:
      return "none";
    case JogPhase::kMoving:
      return "moving";
    case JogPhase::kSettling:
      return "settling";
    case JogPhase::kDone:
      return "done";
    case JogPhase::kAborted:
      return "aborted";
    case JogPhase::kRefused:
      return "refused";
  }
  return "unknown";
}

struct JogReport {
  std::uint32_t id = 0;
  JogPhase phase = JogPhase::kNone;
  const char* reason = "";  // why it was refused, aborted or how it ended (a string literal)
  double speed_mps = 0.0, distance_m = 0.0;  // as asked
  double elapsed_s = 0.0;
  double travel_m = 0.0;           // position actual at the end minus at the start
  double mean_velocity_mps = 0.0;  // velocity actual over the cruise (0 before it)
  double initial_sway_rad = 0.0;   // swing amplitude when it started
  double expected_sway_rad = 0.0;  // the model's largest |theta| so far
  double sway_peak_rad = 0.0;      // the largest |theta - theta at the start| measured
  double sway_correlation = 0.0;   // of the measured with the model's swing, -1 .. 1
  std::uint32_t theta_samples = 0;
  bool drive_disabled = false;  // it ended with the drive's quick stop (see reason)
};

// What the jog found, as the keys to change. `moved_as_commanded`: the operator's answer to
// "did the trolley move the way the command said (forward = the forward button's way)?";
// without it both cases are given.
enum class EncoderFinding : std::uint8_t { kAgrees, kReversed, kNoMotion, kUnknown };
enum class SwayFinding : std::uint8_t { kLags, kLeads, kInconclusive, kNoSamples };
struct JogVerdict {
  EncoderFinding encoder = EncoderFinding::kUnknown;
  SwayFinding sway = SwayFinding::kNoSamples;  // relative to the command
  // Only with the operator's answer (else both stay empty):
  std::optional<bool> change_invert_direction;
  std::optional<bool> change_invert_sign;  // empty also when the sway is inconclusive
};
// |correlation| at least this decides the sway's sign.
constexpr double kJogSwayCorrelationMin = 0.5;
// The encoder's travel must be at least this fraction of the distance to judge its sign.
constexpr double kJogTravelFractionMin = 0.25;
inline JogVerdict jog_verdict(const JogReport& r, std::optional<bool> moved_as_commanded) {
  JogVerdict v;
  if (r.phase == JogPhase::kNone || r.phase == JogPhase::kRefused) return v;
  const double command = r.speed_mps < 0.0 ? -1.0 : 1.0;
  if (std::abs(r.travel_m) < kJogTravelFractionMin * r.distance_m) {
    v.encoder = EncoderFinding::kNoMotion;
  } else {
    // The position must count the move the command's way, and the velocity too where the
    // cruise was long enough to average it.
    const bool position_agrees = r.travel_m * command > 0.0;
    const bool velocity_agrees = r.mean_velocity_mps == 0.0 || r.mean_velocity_mps * command > 0.0;
    v.encoder =
        position_agrees && velocity_agrees ? EncoderFinding::kAgrees : EncoderFinding::kReversed;
  }
  if (r.theta_samples == 0) {
    v.sway = SwayFinding::kNoSamples;
  } else if (r.sway_correlation >= kJogSwayCorrelationMin) {
    v.sway = SwayFinding::kLags;
  } else if (r.sway_correlation <= -kJogSwayCorrelationMin) {
    v.sway = SwayFinding::kLeads;
  } else {
    v.sway = SwayFinding::kInconclusive;
  }
  if (!moved_as_commanded) return v;
  v.change_invert_direction = !*moved_as_commanded;
  // The payload lags behind the cart's real motion: against the command when the cart moved
  // the other way.
  if (v.sway == SwayFinding::kLags) v.change_invert_sign = !*moved_as_commanded;
  if (v.sway == SwayFinding::kLeads) v.change_invert_sign = *moved_as_commanded;
  return v;
}

}  // namespace antisway::core
