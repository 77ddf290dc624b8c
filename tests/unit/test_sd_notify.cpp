// The sd_notify(3) protocol: a fake NOTIFY_SOCKET (an AF_UNIX datagram socket, by path and in the
// abstract namespace) receives exactly the datagrams systemd expects, and the watchdog is read
// from the environment systemd sets.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "daemon/systemd/notify.hpp"

namespace antisway::systemd {
namespace {

using namespace std::chrono_literals;

// The receiving end systemd would hold.
class FakeNotifySocket {
 public:
  // `address` as in NOTIFY_SOCKET: "/path" or "@abstract-name".
  explicit FakeNotifySocket(std::string address) : address_(std::move(address)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, address_.data(), address_.size());
    socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
    if (address_[0] == '@') {
      addr.sun_path[0] = '\0';
    } else {
      ++length;  // the terminating NUL of a path
    }
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), length) != 0) {
      throw std::runtime_error("bind " + address_ + ": " + std::strerror(errno));
    }
  }
  ~FakeNotifySocket() {
    ::close(fd_);
    if (address_[0] == '/') ::unlink(address_.c_str());
  }
  // One datagram, or "<none>" when nothing arrives within a second.
  std::string receive() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 1000) != 1) return "<none>";
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    return n < 0 ? "<error>" : std::string(buf, static_cast<std::size_t>(n));
  }
  bool nothing_pending() {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, 0) == 0;
  }

 private:
  std::string address_;
  int fd_ = -1;
};

std::string temp_socket_path() {
  return (std::filesystem::temp_directory_path() /
          ("antisway-notify-" + std::to_string(::getpid()) + ".sock"))
      .string();
}

class EnvironmentGuard {
 public:
  EnvironmentGuard() { clear(); }
  ~EnvironmentGuard() { clear(); }

 private:
  static void clear() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
};

// The notifier the daemon gets under a unit whose NOTIFY_SOCKET is `address`.
Notifier notifier_for(const std::string& address) {
  ::setenv("NOTIFY_SOCKET", address.c_str(), 1);
  return Notifier::from_environment();
}

TEST(SdNotify, SendsReadyStatusWatchdogAndStoppingDatagrams) {
  EnvironmentGuard guard;
  const std::string path = temp_socket_path();
  FakeNotifySocket systemd(path);
  Notifier n = notifier_for(path);
  ASSERT_TRUE(n.enabled()) << n.error();

  EXPECT_TRUE(n.status("commissioning: drive SDO 3/12"));
  EXPECT_EQ(systemd.receive(), "STATUS=commissioning: drive SDO 3/12");
  EXPECT_TRUE(n.ready());
  EXPECT_EQ(systemd.receive(), "READY=1");
  EXPECT_TRUE(n.ready("ready: cart held"));
  EXPECT_EQ(systemd.receive(), "READY=1\nSTATUS=ready: cart held");
  EXPECT_TRUE(n.watchdog());
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
  EXPECT_TRUE(n.status("two\nlines"));  // a newline would start a new assignment
  EXPECT_EQ(systemd.receive(), "STATUS=two lines");
  EXPECT_TRUE(n.extend_timeout(5s));
  EXPECT_EQ(systemd.receive(), "EXTEND_TIMEOUT_USEC=5000000");
  EXPECT_TRUE(n.stopping("stopping: bringing the cart to rest"));
  EXPECT_EQ(systemd.receive(), "STOPPING=1\nSTATUS=stopping: bringing the cart to rest");
  EXPECT_TRUE(systemd.nothing_pending());
}

TEST(SdNotify, AbstractNamespaceAddress) {
  const std::string address = "@antisway-notify-test-" + std::to_string(::getpid());
  EnvironmentGuard guard;
  FakeNotifySocket systemd(address);
  Notifier n = notifier_for(address);
  ASSERT_TRUE(n.enabled()) << n.error();
  EXPECT_TRUE(n.ready());
  EXPECT_EQ(systemd.receive(), "READY=1");
}

TEST(SdNotify, FromEnvironmentReadsSocketAndWatchdog) {
  EnvironmentGuard guard;
  const std::string path = temp_socket_path();
  FakeNotifySocket systemd(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);  // WatchdogSec=2s
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  Notifier n = Notifier::from_environment();
  ASSERT_TRUE(n.enabled()) << n.error();
  ASSERT_TRUE(n.watchdog_timeout().has_value());
  EXPECT_EQ(*n.watchdog_timeout(), 2s);
  EXPECT_EQ(*n.watchdog_ping_period(), 1s);
  EXPECT_TRUE(n.watchdog());
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
}

TEST(SdNotify, WatchdogOfAnotherProcessIsNotOurs) {
  EnvironmentGuard guard;
  const std::string path = temp_socket_path();
  FakeNotifySocket systemd(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
  const Notifier n = Notifier::from_environment();
  EXPECT_TRUE(n.enabled());
  EXPECT_FALSE(n.watchdog_timeout().has_value());
  EXPECT_FALSE(n.watchdog_ping_period().has_value());
}

TEST(SdNotify, WatchdogWithoutPidAndMalformedValues) {
  EnvironmentGuard guard;
  ::setenv("NOTIFY_SOCKET", "@x", 1);
  ::setenv("WATCHDOG_USEC", "500000", 1);
  EXPECT_EQ(*Notifier::from_environment().watchdog_timeout(), 500ms);
  for (const char* bad : {"", "0", "-5", "2s", "abc"}) {
    ::setenv("WATCHDOG_USEC", bad, 1);
    EXPECT_FALSE(Notifier::from_environment().watchdog_timeout().has_value()) << bad;
  }
}

TEST(SdNotify, EverythingIsANoOpWithoutNotifySocket) {
  EnvironmentGuard guard;
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  Notifier n = Notifier::from_environment();
  EXPECT_FALSE(n.enabled());
  EXPECT_TRUE(n.error().empty());
  EXPECT_FALSE(n.ready());
  EXPECT_FALSE(n.status("x"));
  EXPECT_FALSE(n.watchdog());
  EXPECT_FALSE(n.stopping());
}

TEST(SdNotify, UnusableAddressFailsWithAReason) {
  EnvironmentGuard guard;
  for (const std::string& address : {std::string("run/notify"), "/" + std::string(200, 'a')}) {
    Notifier n = notifier_for(address);
    EXPECT_FALSE(n.ready()) << address;
    EXPECT_NE(n.error().find("NOTIFY_SOCKET '" + address + "'"), std::string::npos) << n.error();
  }
}

TEST(SdNotify, SendingToAVanishedSocketFailsQuietly) {
  EnvironmentGuard guard;
  Notifier n = notifier_for(temp_socket_path() + ".gone");
  ASSERT_TRUE(n.enabled());
  EXPECT_FALSE(n.ready());
}

}  // namespace
}  // namespace antisway::systemd
