#include "daemon/ctl/control_client.hpp"

#include <grp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace antisway::ctl {
namespace {

std::string errno_text(int err) {
  const char* name = strerrorname_np(err);
  return std::string(name != nullptr ? name : "errno " + std::to_string(err)) + " (" +
         std::strerror(err) + ")";
}

std::string group_name(gid_t gid) {
  char buffer[4096];
  group entry{};
  group* result = nullptr;
  if (::getgrgid_r(gid, &entry, buffer, sizeof buffer, &result) == 0 && result != nullptr) {
    return result->gr_name;
  }
  return "gid " + std::to_string(gid);
}

// The group that grants access: the socket's, or (when its directory cannot be searched) the
// directory's.
std::string needed_group(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) return group_name(st.st_gid);
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "."
                          : slash == 0               ? "/"
                                                     : path.substr(0, slash);
  if (::stat(dir.c_str(), &st) == 0) return group_name(st.st_gid);
  return "antisway";
}

std::string connect_error(const std::string& path, int err) {
  switch (err) {
    case ENOENT:
      return "antiswayd is not running or the socket path is wrong: " + path + ": " +
             errno_text(err) +
             " (is the service up? systemctl status antiswayd; or pass --socket PATH)";
    case ECONNREFUSED:
      return "antiswayd is not running (the socket exists but nobody accepts on it): " + path +
             ": " + errno_text(err) + " (systemctl status antiswayd)";
    case EACCES:
    case EPERM: {
      const std::string group = needed_group(path);
      return "permission denied on " + path + ": " + errno_text(err) +
             ": the control socket is for members of group '" + group +
             "'; add yourself with `sudo usermod -aG " + group +
             " $USER` and log in again, or run as root";
    }
    case EAGAIN:
      return "antiswayd is not accepting connections (backlog full): " + path + ": " +
             errno_text(err);
    default:
      return "cannot connect to antiswayd at " + path + ": " + errno_text(err);
  }
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::string control_request(const std::string& socket_path, std::string_view request,
                            std::chrono::milliseconds timeout) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.empty() || socket_path.size() >= sizeof(addr.sun_path)) {
    throw ControlConnectionError("socket path '" + socket_path + "' must be 1 to " +
                                 std::to_string(sizeof(addr.sun_path) - 1) + " bytes long");
  }
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);

  Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) throw ControlConnectionError("socket(AF_UNIX): " + errno_text(errno));
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>(timeout.count() % 1000 * 1000);
  ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);

  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    throw ControlConnectionError(connect_error(socket_path, errno));
  }

  std::string line(request);
  line += '\n';
  std::size_t sent = 0;
  int send_error = 0;
  while (sent < line.size()) {
    const ssize_t n = ::send(fd.get(), line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      send_error = errno;
      // The server may have answered and closed before reading (e.g. "error: busy"): read that.
      if (send_error == EPIPE || send_error == ECONNRESET) break;
      throw ControlConnectionError("sending the request to antiswayd at " + socket_path + ": " +
                                   errno_text(send_error));
    }
    sent += static_cast<std::size_t>(n);
  }
  auto no_reply = [&] {
    return ControlConnectionError("antiswayd at " + socket_path +
                                  " closed the connection without a reply" +
                                  (send_error != 0 ? ": " + errno_text(send_error) : ""));
  };

  std::string reply;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::recv(fd.get(), buf, sizeof buf, 0);
    if (n == 0) {
      if (reply.empty()) throw no_reply();
      return reply;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      // The server closes right after an error reply even when it did not read all we sent;
      // the kernel then reports ECONNRESET after the reply, instead of end of file.
      if (errno == ECONNRESET) {
        if (reply.empty()) throw no_reply();
        return reply;
      }
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        throw ControlConnectionError("antiswayd at " + socket_path + " did not answer within " +
                                     std::to_string(timeout.count()) + " ms");
      }
      throw ControlConnectionError("reading the reply of antiswayd at " + socket_path + ": " +
                                   errno_text(errno));
    }
    reply.append(buf, static_cast<std::size_t>(n));
  }
}

}  // namespace antisway::ctl
