#pragma once
// What `antiswayctl jog` prints: the jog's measurements and, from core::jog_verdict, the YAML
// keys to change. Without the operator's answer to "did the trolley move the way it was told?"
// both cases are printed (a wrong drive.scaling.invert_direction turns command and feedback
// alike, so no sensor of the axis can tell it).

#include <optional>
#include <string>

#include "daemon/core/jog_report.hpp"
#include "daemon/ctl/status.hpp"

namespace antisway::ctl {

// The report as the loop wrote it (its reason text aside), for core::jog_verdict.
core::JogReport to_report(const JogStatus& status);
// Whether the jog is over (done, aborted or refused).
bool jog_finished(const JogStatus& status);
std::string jog_text(const JogStatus& status, std::optional<bool> moved_as_commanded);

}  // namespace antisway::ctl
