#include "daemon/systemd/notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

namespace antisway::systemd {
namespace {

std::string one_line(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

}  // namespace

Notifier Notifier::from_environment() {
  Notifier n;
  const char* socket = std::getenv("NOTIFY_SOCKET");
  n.enabled_ = socket != nullptr && *socket != '\0';
  // > 0: enabled and ours; 0: off or another process's; < 0: a malformed WATCHDOG_USEC/PID.
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) n.watchdog_ = std::chrono::microseconds(usec);
  return n;
}

bool Notifier::notify(std::string_view state) {
  if (!enabled_) return false;
  const int r = sd_notify(0, std::string(state).c_str());
  if (r > 0) return true;
  const char* socket = std::getenv("NOTIFY_SOCKET");
  error_ = "sd_notify to NOTIFY_SOCKET '" + std::string(socket != nullptr ? socket : "") +
           "': " + (r < 0 ? std::strerror(-r) : "NOTIFY_SOCKET is no longer set");
  return false;
}

bool Notifier::ready(std::string_view text) {
  return notify(text.empty() ? std::string("READY=1") : "READY=1\nSTATUS=" + one_line(text));
}

bool Notifier::status(std::string_view text) { return notify("STATUS=" + one_line(text)); }

bool Notifier::watchdog() { return notify("WATCHDOG=1"); }

bool Notifier::stopping(std::string_view text) {
  return notify(text.empty() ? std::string("STOPPING=1") : "STOPPING=1\nSTATUS=" + one_line(text));
}

bool Notifier::extend_timeout(std::chrono::microseconds more) {
  return notify("EXTEND_TIMEOUT_USEC=" + std::to_string(more.count()));
}

std::optional<std::chrono::microseconds> Notifier::watchdog_ping_period() const noexcept {
  if (!watchdog_) return std::nullopt;
  return *watchdog_ / 2;
}

}  // namespace antisway::systemd
