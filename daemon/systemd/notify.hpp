// systemd service notifications: libsystemd's sd_notify(3) to the socket named by $NOTIFY_SOCKET,
// and the watchdog period from sd_watchdog_enabled(3). Every call is a no-op returning false when
// $NOTIFY_SOCKET is unset, i.e. when the daemon does not run under a Type=notify unit.
//
// One thread (the daemon's main thread, never the RT loop) calls it: a notification is a
// socket(), sendmsg() and close() inside libsystemd.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace antisway::systemd {

class Notifier {
 public:
  // Disabled: every call is a no-op.
  Notifier() = default;
  // Enabled when NOTIFY_SOCKET is set. The watchdog (WATCHDOG_USEC) is ours only when
  // WATCHDOG_PID is unset or names this process.
  static Notifier from_environment();

  bool enabled() const noexcept { return enabled_; }
  // Why the last notification could not be sent (e.g. an unusable NOTIFY_SOCKET); empty when
  // every one was.
  const std::string& error() const noexcept { return error_; }

  // The service is up (commissioning done): READY=1, with STATUS= when `text` is not empty.
  bool ready(std::string_view text = {});
  // STATUS=text: one line shown by `systemctl status` (newlines are replaced by spaces).
  bool status(std::string_view text);
  // WATCHDOG=1. Call every watchdog_ping_period(), only while the RT loop is healthy.
  bool watchdog();
  // STOPPING=1, with STATUS= when `text` is not empty.
  bool stopping(std::string_view text = {});
  // EXTEND_TIMEOUT_USEC: more time for a long start-up step (e.g. commissioning).
  bool extend_timeout(std::chrono::microseconds more);
  // Sends `state` as is (one or more "KEY=VALUE" lines); true once systemd's socket has it.
  bool notify(std::string_view state);

  // WatchdogSec= as passed by systemd; nullopt when the watchdog is off or not ours.
  std::optional<std::chrono::microseconds> watchdog_timeout() const noexcept { return watchdog_; }
  // Half the watchdog timeout (the period sd_watchdog_enabled(3) recommends), or nullopt.
  std::optional<std::chrono::microseconds> watchdog_ping_period() const noexcept;

 private:
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
  std::string error_;
};

}  // namespace antisway::systemd
