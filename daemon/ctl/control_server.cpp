#include "daemon/ctl/control_server.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "daemon/ctl/control_request.hpp"

namespace antisway::ctl {
namespace {

constexpr std::size_t kReadChunk = 512;
constexpr std::size_t kReplyChunkBytes = 64 * 1024;  // trace rows are formatted this much at a time

std::string errno_text(int err) {
  const char* name = strerrorname_np(err);
  return std::string(name != nullptr ? name : "errno " + std::to_string(err)) + " (" +
         std::strerror(err) + ")";
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error("control socket " + path + ": " + what + ": " + errno_text(err));
}

sockaddr_un make_address(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    throw std::runtime_error("control socket path '" + path + "' must be 1 to " +
                             std::to_string(sizeof(addr.sun_path) - 1) + " bytes long");
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

// True when some process accepts connections on the socket at `path`.
bool someone_listens(const sockaddr_un& addr) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const bool connected = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  ::close(fd);
  return connected;
}

// A socket file may be replaced only when nobody is listening on it (a crashed daemon's leftover).
void remove_stale_socket(const std::string& path, const sockaddr_un& addr) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    fail(path, "lstat", errno);
  }
  if (!S_ISSOCK(st.st_mode)) {
    throw std::runtime_error("control socket " + path +
                             ": the path exists and is not a socket; refusing to replace it");
  }
  if (someone_listens(addr)) {
    throw std::runtime_error("control socket " + path +
                             ": another process (a running antiswayd?) is listening on it");
  }
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) fail(path, "unlink stale socket", errno);
}

// Looks up a group id by name; false when the group does not exist.
bool find_group(const std::string& name, gid_t& gid) {
  std::vector<char> buffer(16384);
  group entry{};
  group* result = nullptr;
  for (;;) {
    const int rc = ::getgrnam_r(name.c_str(), &entry, buffer.data(), buffer.size(), &result);
    if (rc == ERANGE && buffer.size() < (1u << 20)) {
      buffer.resize(buffer.size() * 2);
      continue;
    }
    if (rc != 0 || result == nullptr) return false;
    gid = result->gr_gid;
    return true;
  }
}

void set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

}  // namespace

ControlServer::ControlServer(ControlServerOptions options, ControlHandlers handlers)
    : options_(std::move(options)), handlers_(std::move(handlers)) {
  if (!handlers_.status || !handlers_.trace || !handlers_.fault_reset) {
    throw std::invalid_argument(
        "ControlServer: the status, trace and fault_reset handlers must all be set");
  }
  if (options_.max_request_bytes < 16) {
    throw std::invalid_argument("ControlServer: max_request_bytes must be at least 16");
  }
  if (options_.max_clients < 1)
    throw std::invalid_argument("ControlServer: max_clients must be >= 1");
  const std::string& path = options_.socket_path;
  const sockaddr_un addr = make_address(path);
  remove_stale_socket(path, addr);

  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) fail(path, "socket(AF_UNIX, SOCK_STREAM)", errno);
  try {
    if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      const int err = errno;
      if (err == ENOENT) {
        throw std::runtime_error("control socket " + path +
                                 ": the directory does not exist (under systemd, "
                                 "RuntimeDirectory=antisway creates /run/antisway)");
      }
      fail(path, "bind", err);
    }
    // Permissions are set before listen(), so no one can connect while they are still wider.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) fail(path, "stat after bind", errno);
    socket_device_ = st.st_dev;
    socket_inode_ = st.st_ino;
    if (!options_.group.empty()) {
      gid_t gid = 0;
      if (!find_group(options_.group, gid)) {
        warnings_.push_back("control socket " + path + ": group '" + options_.group +
                            "' does not exist; the socket keeps group id " +
                            std::to_string(st.st_gid) + " (create it: useradd --system " +
                            options_.group + ")");
      } else if (gid != st.st_gid && ::chown(path.c_str(), static_cast<uid_t>(-1), gid) != 0) {
        warnings_.push_back("control socket " + path + ": cannot give it group '" + options_.group +
                            "': " + errno_text(errno) +
                            " (run the daemon with Group=" + options_.group + ")");
      }
    }
    if (::chmod(path.c_str(), 0660) != 0) fail(path, "chmod 0660", errno);
    if (::listen(listen_fd_, 16) != 0) fail(path, "listen", errno);
  } catch (...) {
    ::close(listen_fd_);
    ::unlink(path.c_str());
    throw;
  }
}

ControlServer::~ControlServer() {
  for (Client& c : clients_) close_client(c);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  // Remove the socket only if it is still ours (not replaced by a newer daemon).
  struct stat st {};
  if (::lstat(options_.socket_path.c_str(), &st) == 0 && st.st_dev == socket_device_ &&
      st.st_ino == socket_inode_) {
    ::unlink(options_.socket_path.c_str());
  }
}

std::size_t ControlServer::serve_once(std::chrono::milliseconds timeout) {
  Clock::time_point now = Clock::now();
  Clock::time_point wake = now + std::max(timeout, std::chrono::milliseconds(0));
  for (const Client& c : clients_) wake = std::min(wake, c.deadline);

  std::vector<pollfd> fds;
  fds.reserve(clients_.size() + 1);
  fds.push_back(pollfd{listen_fd_, POLLIN, 0});
  for (const Client& c : clients_) {
    fds.push_back(pollfd{c.fd, static_cast<short>(c.replying ? POLLOUT : POLLIN), 0});
  }
  const auto wait = std::chrono::ceil<std::chrono::milliseconds>(wake - now).count();
  const int ready = ::poll(fds.data(), fds.size(), static_cast<int>(std::max<long>(0, wait)));
  now = Clock::now();

  std::size_t answered = 0;
  if (ready > 0) {
    // Clients first (fds[i + 1] is clients_[i]); accepting may append to clients_.
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      Client& c = clients_[i];
      const short ev = fds[i + 1].revents;
      if (ev == 0) continue;
      if (!c.replying && (ev & (POLLIN | POLLHUP | POLLERR))) read_from(c, now, answered);
      if (c.fd >= 0 && c.replying && (ev & (POLLOUT | POLLHUP | POLLERR))) write_to(c, now);
    }
    if (fds[0].revents & POLLIN) accept_pending(now);
  }
  for (Client& c : clients_) {
    if (c.fd >= 0 && now >= c.deadline) close_client(c);  // too slow to send or to read
  }
  std::erase_if(clients_, [](const Client& c) { return c.fd < 0; });
  return answered;
}

void ControlServer::accept_pending(Clock::time_point now) {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN: no more; other errors (EMFILE, ...): try again next call
    if (clients_.size() >= options_.max_clients) {
      static constexpr char kBusy[] = "error: busy, too many control connections\n";
      (void)::send(fd, kBusy, sizeof kBusy - 1, MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      continue;
    }
    set_nonblocking(fd);
    Client c;
    c.fd = fd;
    c.deadline = now + options_.client_timeout;
    clients_.push_back(std::move(c));
  }
}

void ControlServer::read_from(Client& c, Clock::time_point now, std::size_t& answered) {
  char buf[kReadChunk];
  // Bounded: at most max_request_bytes + one chunk is ever read from a client.
  while (!c.replying) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) close_client(c);
      return;
    }
    if (n == 0) {  // the client closed its side: take what it sent as the request, if anything
      if (c.request.empty()) {
        close_client(c);
        return;
      }
      answer(c, c.request, now);
      ++answered;
      break;
    }
    c.request.append(buf, static_cast<std::size_t>(n));
    const RequestFraming framing = frame_request(c.request, options_.max_request_bytes);
    if (framing.kind == RequestFraming::Kind::kLine) {
      answer(c, std::string_view(c.request).substr(0, framing.line_bytes), now);
      ++answered;
      break;
    }
    if (framing.kind == RequestFraming::Kind::kTooLong) {
      c.reply = request_too_long_reply(options_.max_request_bytes);
      c.replying = true;
      c.deadline = now + options_.client_timeout;
      ++answered;
      break;
    }
  }
  if (c.replying) write_to(c, now);
}

void ControlServer::answer(Client& c, std::string_view line, Clock::time_point now) {
  const ControlRequest request =
      parse_control_request(line, options_.max_trace_seconds, options_.jog);
  c.request.clear();  // `line` may point into c.request: parsed above, released here
  c.request.shrink_to_fit();
  c.replying = true;
  c.deadline = now + options_.client_timeout;

  try {
    switch (request.kind) {
      case ControlRequest::Kind::kStatus:
        c.reply = to_json(handlers_.status());
        break;
      case ControlRequest::Kind::kTrace:
        c.rows = handlers_.trace(request.trace_seconds);
        c.next_row = 0;
        c.reply = std::string(kTraceCsvHeader) + "\n";
        break;
      case ControlRequest::Kind::kFaultReset: {
        const FaultResetResult result = handlers_.fault_reset();
        c.reply = result.accepted ? "ok: " + result.message + "\n"
                                  : "error: fault reset refused: " + result.message + "\n";
        break;
      }
      case ControlRequest::Kind::kJog:
        if (!handlers_.jog) {
          c.reply = "error: jog is not available in this daemon\n";
        } else {
          const JogStartResult r = handlers_.jog(request.jog);
          c.reply = r.accepted ? "ok: jog " + std::to_string(r.id) + " started: " + r.message + "\n"
                               : "error: jog refused: " + r.message + "\n";
        }
        break;
      case ControlRequest::Kind::kInvalid:
        c.reply = request.error_reply;
        break;
    }
  } catch (const std::exception& e) {  // a handler failed: tell the operator, keep serving
    c.rows.clear();
    c.reply = "error: " + request.command + " failed: " + e.what() + "\n";
  }
}

void ControlServer::refill(Client& c) {
  if (c.reply_sent < c.reply.size() || c.next_row >= c.rows.size()) return;
  c.reply.clear();
  c.reply_sent = 0;
  // Format a bounded slice so that a long trace never holds up the caller's loop.
  const std::size_t rows_per_chunk = kReplyChunkBytes / 128;
  const std::size_t n = std::min(rows_per_chunk, c.rows.size() - c.next_row);
  append_trace_csv_rows(c.reply, std::span<const TraceRow>(c.rows).subspan(c.next_row, n));
  c.next_row += n;
}

void ControlServer::write_to(Client& c, Clock::time_point now) {
  for (int chunks = 0; chunks < 16; ++chunks) {
    refill(c);
    if (c.reply_sent >= c.reply.size()) {  // all written: the reply ends with the connection
      close_client(c);
      return;
    }
    const ssize_t n = ::send(c.fd, c.reply.data() + c.reply_sent, c.reply.size() - c.reply_sent,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) close_client(c);  // EPIPE: the client left
      return;
    }
    c.reply_sent += static_cast<std::size_t>(n);
    c.deadline = now + options_.client_timeout;  // progress: the client is reading
  }
}

void ControlServer::close_client(Client& c) {
  if (c.fd < 0) return;
  ::close(c.fd);
  c.fd = -1;
  c.rows.clear();
  c.reply.clear();
}

}  // namespace antisway::ctl
