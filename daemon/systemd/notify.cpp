#include "daemon/systemd/notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <string>

namespace antisway::systemd {
namespace {

std::optional<std::chrono::microseconds> watchdog_from_environment() {
  const char* usec = std::getenv("WATCHDOG_USEC");
  if (usec == nullptr) return std::nullopt;
  if (const char* pid = std::getenv("WATCHDOG_PID"); pid != nullptr) {
    long value = 0;
    const auto [end, ec] = std::from_chars(pid, pid + std::strlen(pid), value);
    if (ec != std::errc() || *end != '\0' || value != static_cast<long>(::getpid())) {
      return std::nullopt;  // the watchdog belongs to another process (e.g. our parent)
    }
  }
  unsigned long long value = 0;
  const auto [end, ec] = std::from_chars(usec, usec + std::strlen(usec), value);
  if (ec != std::errc() || *end != '\0' || value == 0) return std::nullopt;
  return std::chrono::microseconds(value);
}

std::string one_line(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

}  // namespace

Notifier Notifier::from_environment() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  if (socket == nullptr || *socket == '\0') return Notifier();
  return Notifier(socket, watchdog_from_environment());
}

Notifier::Notifier(const std::string& socket_address,
                   std::optional<std::chrono::microseconds> watchdog)
    : watchdog_(watchdog) {
  if (socket_address.empty() || (socket_address[0] != '/' && socket_address[0] != '@')) {
    error_ = "NOTIFY_SOCKET '" + socket_address +
             "' is neither an absolute path nor an abstract socket (@name); notifications off";
    return;
  }
  if (socket_address.size() >= sizeof(sockaddr_un::sun_path)) {
    error_ = "NOTIFY_SOCKET '" + socket_address + "' is too long; notifications off";
    return;
  }
  address_ = socket_address;
  if (address_[0] == '@') address_[0] = '\0';
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) error_ = std::string("socket(AF_UNIX, SOCK_DGRAM): ") + std::strerror(errno);
}

Notifier::~Notifier() {
  if (fd_ >= 0) ::close(fd_);
}

Notifier::Notifier(Notifier&& other) noexcept
    : fd_(other.fd_),
      address_(std::move(other.address_)),
      watchdog_(other.watchdog_),
      error_(std::move(other.error_)) {
  other.fd_ = -1;
}

Notifier& Notifier::operator=(Notifier&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    address_ = std::move(other.address_);
    watchdog_ = other.watchdog_;
    error_ = std::move(other.error_);
    other.fd_ = -1;
  }
  return *this;
}

bool Notifier::notify(std::string_view state) {
  if (fd_ < 0) return false;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, address_.data(), address_.size());
  // Abstract addresses are not NUL-terminated: their length is part of the address.
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size() +
                                             (address_[0] == '\0' ? 0 : 1));
  for (;;) {
    const ssize_t n = ::sendto(fd_, state.data(), state.size(), MSG_NOSIGNAL,
                               reinterpret_cast<const sockaddr*>(&addr), length);
    if (n >= 0) return true;
    if (errno != EINTR) return false;
  }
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
