// The daemon's operator socket: a Unix stream socket answering one-line requests.
//
// Protocol: the client connects, sends one request line ("\n"-terminated, at most
// max_request_bytes), and reads the reply until the server closes the connection.
//   status           -> the DaemonStatus JSON (one object and a newline)
//   trace SECONDS    -> CSV: kTraceCsvHeader, then the last SECONDS of trace rows
//   fault-reset      -> "ok: <message>" or "error: fault reset refused: <message>"
//   jog AXIS SPEED DISTANCE -> "ok: jog N started: <message>" or "error: jog refused: <message>"
//                       (the bring-up jog, daemon/ctl/jog_request.hpp; its report is in status)
//   anything else    -> "error: ..." (one line)
// Every error reply is one line starting with "error: ".
//
// Permissions: the socket is created 0660 and given the configured group (when the group exists
// and differs from the process's), so only the service user and that group's members may connect.
// Under systemd, RuntimeDirectory=antisway creates /run/antisway owned by User=/Group= and
// Group=antisway makes the socket's group right from the start (no chown needed).
//
// Not thread-safe: one thread (the daemon's normal-priority thread, never the RT loop) calls
// serve_once() in its loop. The handlers run on that thread.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "daemon/ctl/jog_request.hpp"
#include "daemon/ctl/status.hpp"
#include "daemon/ctl/trace_csv.hpp"

namespace antisway::ctl {

struct ControlServerOptions {
  std::string socket_path = "/run/antisway/antiswayd.sock";
  // Group that may use the socket; empty: keep the process's group.
  std::string group = "antisway";
  std::size_t max_request_bytes = 256;
  // A client must send its request line within this time of connecting, and must keep reading
  // the reply (no more than this time without progress), or it is disconnected.
  std::chrono::milliseconds client_timeout{2000};
  std::size_t max_clients = 4;  // more are answered "error: busy" and closed at once
  double max_trace_seconds = 600.0;
  JogLimits jog;
};

struct FaultResetResult {
  bool accepted = false;
  std::string message;  // what was reset, or why it was refused
};

struct ControlHandlers {
  std::function<DaemonStatus()> status;
  // Rows of the last `seconds` seconds, oldest first.
  std::function<std::vector<TraceRow>(double seconds)> trace;
  std::function<FaultResetResult()> fault_reset;
  // Optional: without it `jog` is answered "not available".
  std::function<JogStartResult(const JogCommand&)> jog;
};

class ControlServer {
 public:
  // Binds and listens. Throws std::runtime_error naming the path on failure (directory missing,
  // path too long, not a socket, another daemon already listening, ...). A stale socket left by a
  // crashed daemon (nobody accepts on it) is replaced.
  ControlServer(ControlServerOptions options, ControlHandlers handlers);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Waits at most `timeout` for activity, then accepts, reads, answers and writes what is ready
  // without blocking. Returns the number of requests answered during this call.
  std::size_t serve_once(std::chrono::milliseconds timeout);

  const std::string& socket_path() const noexcept { return options_.socket_path; }
  std::size_t client_count() const noexcept { return clients_.size(); }
  // Non-fatal set-up problems (e.g. the configured group does not exist), for the daemon's log.
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Client {
    int fd = -1;
    Clock::time_point deadline;
    std::string request;    // bytes received so far
    bool replying = false;  // the request was answered; the reply is being written
    std::string reply;      // the part of the reply not yet written, from reply_sent
    std::size_t reply_sent = 0;
    std::vector<TraceRow> rows;  // trace rows still to format into `reply`
    std::size_t next_row = 0;
  };

  void accept_pending(Clock::time_point now);
  void read_from(Client& client, Clock::time_point now, std::size_t& answered);
  void write_to(Client& client, Clock::time_point now);
  void answer(Client& client, std::string_view request, Clock::time_point now);
  void refill(Client& client);
  void close_client(Client& client);

  ControlServerOptions options_;
  ControlHandlers handlers_;
  int listen_fd_ = -1;
  dev_t socket_device_ = 0;
  ino_t socket_inode_ = 0;
  std::vector<Client> clients_;
  std::vector<std::string> warnings_;
};

}  // namespace antisway::ctl
