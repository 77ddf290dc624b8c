#include "daemon/ctl/jog_text.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace antisway::ctl {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

core::JogPhase phase_of(std::string_view text) {
  for (const core::JogPhase p :
       {core::JogPhase::kMoving, core::JogPhase::kSettling, core::JogPhase::kDone,
        core::JogPhase::kAborted, core::JogPhase::kRefused}) {
    if (text == core::to_string(p)) return p;
  }
  return core::JogPhase::kNone;
}

std::string format(const char* fmt, auto... args) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, args...);
  return buffer;
}

const char* yes_no(bool value) { return value ? "true" : "false"; }

std::string key_line(const char* key, bool current, std::optional<bool> change) {
  if (!change) return format("    %s: cannot tell (see above)\n", key);
  if (*change) return format("    %s: change to %s\n", key, yes_no(!current));
  return format("    %s: %s is right\n", key, yes_no(current));
}

}  // namespace

core::JogReport to_report(const JogStatus& s) {
  core::JogReport r;
  r.id = s.id;
  r.phase = phase_of(s.phase.view());
  r.speed_mps = s.speed_mps;
  r.distance_m = s.distance_m;
  r.elapsed_s = s.elapsed_s;
  r.travel_m = s.travel_m;
  r.mean_velocity_mps = s.mean_velocity_mps;
  r.initial_sway_rad = s.initial_sway_rad;
  r.expected_sway_rad = s.expected_sway_rad;
  r.sway_peak_rad = s.sway_peak_rad;
  r.sway_correlation = s.sway_correlation;
  r.theta_samples = s.theta_samples;
  r.drive_disabled = s.drive_disabled;
  return r;
}

bool jog_finished(const JogStatus& s) {
  const core::JogPhase p = phase_of(s.phase.view());
  return p == core::JogPhase::kDone || p == core::JogPhase::kAborted ||
         p == core::JogPhase::kRefused;
}

std::string jog_text(const JogStatus& s, std::optional<bool> moved_as_commanded) {
  const core::JogReport r = to_report(s);
  const char* way = s.speed_mps < 0.0 ? "backward" : "forward";
  std::string out = format("jog %u: %s: %s\n", s.id, std::string(s.phase.view()).c_str(),
                           std::string(s.reason.view()).c_str());
  out += format("  asked:   %.3f m %s at %.3f m/s (%s mode), anti-sway off\n", s.distance_m, way,
                std::abs(s.speed_mps), std::string(s.drive_mode.view()).c_str());
  if (r.phase == core::JogPhase::kRefused || r.phase == core::JogPhase::kNone) return out;

  const core::JogVerdict v = core::jog_verdict(r, moved_as_commanded);
  out += format(
      "  encoder: position actual moved %+.4f m, velocity actual %+.4f m/s over the "
      "cruise (%.2f s)\n",
      s.travel_m, s.mean_velocity_mps, s.elapsed_s);
  switch (v.encoder) {
    case core::EncoderFinding::kAgrees:
      out += "           -> agrees with the command's sign\n";
      break;
    case core::EncoderFinding::kReversed:
      out +=
          "           -> REVERSED against the command: the drive's feedback and its command have\n"
          "              opposite polarities. drive.scaling.invert_direction cannot fix that (it\n"
          "              turns both): set the drive's polarity (0x607E) or the encoder's counting\n"
          "              direction. The drive was quick-stopped and disabled.\n";
      break;
    case core::EncoderFinding::kNoMotion:
      out +=
          "           -> the cart hardly moved: brake, drive limits or scaling "
          "(drive.scaling.*)?\n";
      break;
    case core::EncoderFinding::kUnknown:
      break;
  }
  out += format(
      "  sway:    %u samples, peak %.2f deg (the model's %.2f deg), correlation %+.2f "
      "with the swing of a payload lagging behind the commanded motion\n",
      s.theta_samples, s.sway_peak_rad * kDegPerRad, s.expected_sway_rad * kDegPerRad,
      s.sway_correlation);
  switch (v.sway) {
    case core::SwayFinding::kLags:
      out += "           -> the payload lagged behind the command\n";
      break;
    case core::SwayFinding::kLeads:
      out += "           -> the payload swung AHEAD of the command\n";
      break;
    case core::SwayFinding::kInconclusive:
      out += format(
          "           -> inconclusive (|correlation| below %.1f): sensor on the rope? swing "
          "before the jog? jog faster\n",
          core::kJogSwayCorrelationMin);
      break;
    case core::SwayFinding::kNoSamples:
      out += "           -> no inclinometer samples: check the inclinometer first\n";
      break;
  }
  if (v.encoder == core::EncoderFinding::kReversed) return out;
  const bool sway_known = v.sway == core::SwayFinding::kLags || v.sway == core::SwayFinding::kLeads;
  if (moved_as_commanded) {
    out += *moved_as_commanded ? "  you saw: the trolley moved the way it was told\n"
                               : "  you saw: the trolley moved the OTHER way\n";
    out += "  keys:\n";
    out +=
        key_line("drive.scaling.invert_direction", s.invert_direction, v.change_invert_direction);
    out += key_line("inclinometer.invert_sign", s.invert_sign, v.change_invert_sign);
    return out;
  }
  // Both cases: the operator did not say which way the trolley went.
  for (const bool moved : {true, false}) {
    const core::JogVerdict c = core::jog_verdict(r, moved);
    out += moved ? format("  if the trolley went %s, as told:\n", way)
                 : std::string("  if it went the other way:\n");
    out +=
        key_line("drive.scaling.invert_direction", s.invert_direction, c.change_invert_direction);
    if (sway_known) {
      out += key_line("inclinometer.invert_sign", s.invert_sign, c.change_invert_sign);
    }
  }
  return out;
}

}  // namespace antisway::ctl
