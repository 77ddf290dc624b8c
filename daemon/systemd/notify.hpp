// systemd service notifications (sd_notify(3) protocol) without libsystemd: datagrams of
// "KEY=VALUE\n" lines sent to the AF_UNIX socket named by $NOTIFY_SOCKET (a path, or "@name" for
// the abstract namespace). Every call is a no-op returning false when $NOTIFY_SOCKET is unset,
// i.e. when the daemon does not run under a Type=notify unit.
//
// Thread-safe: each notification is one sendto() on a socket opened at construction.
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
  // Reads NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID (the watchdog is ours only when
  // WATCHDOG_PID is unset or names this process). An unusable NOTIFY_SOCKET leaves the notifier
  // disabled, with the reason in error().
  static Notifier from_environment();
  // For tests and explicit set-ups: `socket_address` as NOTIFY_SOCKET would give it.
  Notifier(const std::string& socket_address, std::optional<std::chrono::microseconds> watchdog);
  ~Notifier();
  Notifier(Notifier&& other) noexcept;
  Notifier& operator=(Notifier&& other) noexcept;
  Notifier(const Notifier&) = delete;
  Notifier& operator=(const Notifier&) = delete;

  bool enabled() const noexcept { return fd_ >= 0; }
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
  // Sends `state` as is (one or more "KEY=VALUE" lines).
  bool notify(std::string_view state);

  // WatchdogSec= as passed by systemd; nullopt when the watchdog is off or not ours.
  std::optional<std::chrono::microseconds> watchdog_timeout() const noexcept { return watchdog_; }
  // Half the watchdog timeout (the period sd_watchdog_enabled(3) recommends), or nullopt.
  std::optional<std::chrono::microseconds> watchdog_ping_period() const noexcept;

 private:
  int fd_ = -1;
  std::string address_;  // sockaddr_un.sun_path bytes (leading NUL for abstract)
  std::optional<std::chrono::microseconds> watchdog_;
  std::string error_;
};

}  // namespace antisway::systemd
