// ControlServer and control_request in one process: the server runs on the test thread
// (serve_once, as the daemon's normal-priority thread does), clients on helper threads or raw
// sockets driven by hand.
#include <grp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/ctl/control_client.hpp"
#include "daemon/ctl/control_server.hpp"

namespace antisway::ctl {
namespace {

using namespace std::chrono_literals;

class TempDir {
 public:
  TempDir() {
    std::string templ = (std::filesystem::temp_directory_path() / "antisway-ctl-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = templ;
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct Fixture {
  int status_calls = 0;
  int fault_resets = 0;
  bool refuse_reset = false;
  double trace_seconds_asked = 0;
  std::vector<TraceRow> rows;

  ControlHandlers handlers() {
    ControlHandlers h;
    h.status = [this] {
      ++status_calls;
      DaemonStatus s;
      s.supervisor_state.assign("operating");
      s.supervisor_reason.assign("operator pressed right");
      s.add_fault(0x8130, "heartbeat lost: inclinometer");
      s.loop.ticks = 42000;
      s.loop.overruns = 1;
      s.loop.wakeup_latency.p99_9_ns = 55000;
      s.bus.tx_queue_full = 9;
      s.drive.present = true;
      s.drive.node_id = 1;
      s.drive.cia402_state.assign("operation-enabled");
      s.scheme.assign("mpc-pid");
      return s;
    };
    h.trace = [this](double seconds) {
      trace_seconds_asked = seconds;
      return rows;
    };
    h.fault_reset = [this] {
      ++fault_resets;
      if (refuse_reset) return FaultResetResult{false, "the cart is still moving"};
      return FaultResetResult{true, "cleared 1 fault"};
    };
    return h;
  }
};

ControlServerOptions options_for(const TempDir& dir) {
  ControlServerOptions o;
  o.socket_path = dir.file("antiswayd.sock");
  o.group = "";
  o.client_timeout = 300ms;
  return o;
}

// Runs control_request on a thread while the test thread serves.
std::string request(ControlServer& server, const std::string& line) {
  std::string reply;
  std::exception_ptr error;
  std::atomic<bool> done{false};
  std::thread client([&] {
    try {
      reply = control_request(server.socket_path(), line, 5s);
    } catch (...) {
      error = std::current_exception();
    }
    done = true;
  });
  while (!done) server.serve_once(10ms);
  client.join();
  if (error) std::rethrow_exception(error);
  return reply;
}

int raw_connect(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Reads what is available until EOF, serving in between; gives up after `rounds` idle rounds.
std::string read_until_eof(ControlServer& server, int fd, int rounds = 500) {
  std::string out;
  char buf[4096];
  for (int i = 0; i < rounds; ++i) {
    server.serve_once(5ms);
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5) <= 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return out;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ADD_FAILURE() << "no EOF from the server";
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(ControlServer, StatusRepliesWithTheSnapshotAsJson) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  const std::string reply = request(server, "status");
  EXPECT_EQ(f.status_calls, 1);
  ASSERT_FALSE(reply.empty());
  EXPECT_EQ(reply.back(), '\n');
  const nlohmann::json json = nlohmann::json::parse(reply);
  EXPECT_EQ(json.at("version"), 1);
  EXPECT_EQ(json.at("supervisor").at("state"), "operating");
  EXPECT_EQ(json.at("supervisor").at("reason"), "operator pressed right");
  const nlohmann::json& faults = json.at("faults");
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_EQ(faults[0].at("code"), 0x8130u);
  EXPECT_EQ(json.at("loop").at("ticks"), 42000u);
  EXPECT_EQ(json.at("loop").at("wakeup_latency_ns").at("p99_9"), 55000);
  EXPECT_EQ(json.at("bus").at("tx_queue_full"), 9u);
  EXPECT_EQ(json.at("nodes").at("drive").at("cia402"), "operation-enabled");
  EXPECT_EQ(json.at("scheme"), "mpc-pid");
}

TEST(ControlServer, TraceRepliesWithCsvRowsOfTheRequestedSpan) {
  TempDir dir;
  Fixture f;
  f.rows = {TraceRow{0.001, 0.5, 0.25, 1.5, -0.125, 0.01, -0.02, 12.5, 3.0, -0.75},
            TraceRow{0.002, 0.5, 0.3, 1.6, -0.1, 0.02, -0.03, 13.0, 3.5, -0.5}};
  ControlServer server(options_for(dir), f.handlers());
  const std::vector<std::string> lines = lines_of(request(server, "trace 2.5"));
  EXPECT_DOUBLE_EQ(f.trace_seconds_asked, 2.5);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0],
            "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance");
  EXPECT_EQ(lines[1], "0.0010,0.5000,0.25,1.5,-0.125,0.01,-0.02,12.5,3,-0.75");
  EXPECT_EQ(lines[2], "0.0020,0.5000,0.3,1.6,-0.1,0.02,-0.03,13,3.5,-0.5");
}

TEST(ControlServer, LongTraceArrivesWhole) {
  TempDir dir;
  Fixture f;
  constexpr int kRows = 20000;  // 20 s at 1 kHz: many chunks and many socket buffers
  for (int i = 0; i < kRows; ++i) {
    TraceRow r;
    r.t_s = (i + 1) * 0.001;
    r.cart_pos_m = i;
    f.rows.push_back(r);
  }
  ControlServer server(options_for(dir), f.handlers());
  const std::vector<std::string> lines = lines_of(request(server, "trace 20"));
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kRows + 1));
  EXPECT_EQ(lines[1], "0.0010,0.0000,0,0,0,0,0,0,0,0");
  EXPECT_EQ(lines[kRows], "20.0000,0.0000,0,19999,0,0,0,0,0,0");
}

TEST(ControlServer, TraceRejectsBadDurations) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  for (const char* bad :
       {"trace", "trace abc", "trace -1", "trace 0", "trace 1e9", "trace 5s", "trace nan"}) {
    const std::string reply = request(server, bad);
    EXPECT_TRUE(reply.starts_with("error: trace needs a duration in seconds"))
        << bad << ": " << reply;
    EXPECT_EQ(lines_of(reply).size(), 1u);
  }
  EXPECT_EQ(f.trace_seconds_asked, 0.0);
}

TEST(ControlServer, FaultResetCallsTheHandler) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  EXPECT_EQ(request(server, "fault-reset"), "ok: cleared 1 fault\n");
  EXPECT_EQ(f.fault_resets, 1);
  f.refuse_reset = true;
  EXPECT_EQ(request(server, "fault-reset"),
            "error: fault reset refused: the cart is still moving\n");
  EXPECT_EQ(f.fault_resets, 2);
  EXPECT_TRUE(
      request(server, "fault-reset now").starts_with("error: fault-reset takes no argument"));
  EXPECT_EQ(f.fault_resets, 2);
}

TEST(ControlServer, JogPassesTheParsedCommandAndAnswersWithItsId) {
  TempDir dir;
  Fixture f;
  ControlHandlers h = f.handlers();
  JogCommand asked;
  int jogs = 0;
  h.jog = [&](const JogCommand& c) {
    asked = c;
    ++jogs;
    return c.speed_mps > 0 ? JogStartResult{true, 4, "0.050 m forward"}
                           : JogStartResult{false, 5, "a travel button is pressed"};
  };
  ControlServerOptions o = options_for(dir);
  o.jog.max_speed_mps = 0.1;
  ControlServer server(o, h);
  EXPECT_EQ(request(server, "jog trolley 0.05 0.05"), "ok: jog 4 started: 0.050 m forward\n");
  EXPECT_EQ(asked.axis, "trolley");
  EXPECT_DOUBLE_EQ(asked.speed_mps, 0.05);
  EXPECT_DOUBLE_EQ(asked.distance_m, 0.05);
  EXPECT_EQ(request(server, "jog trolley -0.05 0.05"),
            "error: jog refused: a travel button is pressed\n");
  // The server's own limits, before the daemon is asked.
  EXPECT_EQ(request(server, "jog trolley 0.2 0.05"),
            "error: the jog's |speed| must be above 0 and at most 0.1 m/s\n");
  EXPECT_EQ(request(server, "jog hoist 0.05 0.05"),
            "error: unknown axis 'hoist' (this daemon drives: trolley)\n");
  EXPECT_EQ(jogs, 2);
  // Without a handler the command is known but not available.
  TempDir other;
  ControlServer plain(options_for(other), f.handlers());
  EXPECT_EQ(request(plain, "jog trolley 0.05 0.05"),
            "error: jog is not available in this daemon\n");
}

TEST(ControlServer, UnknownCommandGetsAClearErrorAndServingGoesOn) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  EXPECT_EQ(request(server, "reboot"),
            "error: unknown command 'reboot'; commands: status, trace SECONDS, fault-reset, jog "
            "AXIS SPEED DISTANCE\n");
  EXPECT_TRUE(request(server, "").starts_with("error: empty request"));
  EXPECT_TRUE(request(server, "  status  \r").starts_with("{\"version\":1"));  // CRLF, spaces
}

TEST(ControlServer, HandlerExceptionBecomesAnErrorReply) {
  TempDir dir;
  Fixture f;
  ControlHandlers h = f.handlers();
  h.status = []() -> DaemonStatus { throw std::runtime_error("snapshot unavailable"); };
  ControlServer server(options_for(dir), h);
  EXPECT_EQ(request(server, "status"), "error: status failed: snapshot unavailable\n");
}

TEST(ControlServer, SocketIsMode0660) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  struct stat st {};
  ASSERT_EQ(::stat(server.socket_path().c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660u);
}

TEST(ControlServer, SocketGetsTheConfiguredGroup) {
  if (::geteuid() != 0) GTEST_SKIP() << "chown to another group needs root";
  const group* g = ::getgrnam("daemon");
  if (g == nullptr) GTEST_SKIP() << "no group 'daemon' on this system";
  const gid_t daemon_gid = g->gr_gid;
  ASSERT_NE(daemon_gid, ::getegid());
  TempDir dir;
  Fixture f;
  ControlServerOptions o = options_for(dir);
  o.group = "daemon";
  ControlServer server(o, f.handlers());
  struct stat st {};
  ASSERT_EQ(::stat(server.socket_path().c_str(), &st), 0);
  EXPECT_EQ(st.st_gid, daemon_gid);
  EXPECT_EQ(st.st_mode & 07777, 0660u);
  EXPECT_TRUE(server.warnings().empty());
}

TEST(ControlServer, MissingGroupIsAWarningNotAFailure) {
  TempDir dir;
  Fixture f;
  ControlServerOptions o = options_for(dir);
  o.group = "no-such-group-antisway";
  ControlServer server(o, f.handlers());
  ASSERT_EQ(server.warnings().size(), 1u);
  EXPECT_NE(server.warnings()[0].find("'no-such-group-antisway' does not exist"),
            std::string::npos);
  struct stat st {};
  ASSERT_EQ(::stat(server.socket_path().c_str(), &st), 0);
  EXPECT_EQ(st.st_gid, ::getegid());
  EXPECT_EQ(st.st_mode & 07777, 0660u);
}

TEST(ControlServer, OversizeRequestIsRejected) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  const int fd = raw_connect(server.socket_path());
  ASSERT_GE(fd, 0);
  const std::string junk(1000, 'x');  // no newline: the server must not wait for one forever
  ASSERT_EQ(::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL), static_cast<ssize_t>(junk.size()));
  const std::string reply = read_until_eof(server, fd);
  ::close(fd);
  EXPECT_TRUE(reply.starts_with("error: request longer than 256 bytes")) << reply;
  EXPECT_EQ(f.status_calls, 0);
  // A line just over the limit, newline included, is rejected too; one at the limit is served.
  EXPECT_TRUE(
      request(server, "status" + std::string(251, ' ')).starts_with("error: request longer"));
  EXPECT_TRUE(request(server, "status" + std::string(250, ' ')).starts_with("{"));
}

TEST(ControlServer, RequestWithoutNewlineIsServedAtEndOfInput) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  const int fd = raw_connect(server.socket_path());
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::send(fd, "status", 6, MSG_NOSIGNAL), 6);
  ::shutdown(fd, SHUT_WR);
  const std::string reply = read_until_eof(server, fd);
  ::close(fd);
  EXPECT_TRUE(reply.starts_with("{\"version\":1")) << reply;
}

TEST(ControlServer, SilentClientIsDisconnectedAfterTheTimeout) {
  TempDir dir;
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  const int fd = raw_connect(server.socket_path());
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::send(fd, "sta", 3, MSG_NOSIGNAL), 3);  // never finishes its line
  for (int i = 0; i < 20 && server.client_count() == 0; ++i) server.serve_once(10ms);
  EXPECT_EQ(server.client_count(), 1u);
  const std::string reply = read_until_eof(server, fd);  // EOF once the timeout (300 ms) expired
  EXPECT_EQ(reply, "");
  EXPECT_EQ(server.client_count(), 0u);
  ::close(fd);
  EXPECT_EQ(f.status_calls, 0);
}

TEST(ControlServer, ClientThatStopsReadingIsDropped) {
  TempDir dir;
  Fixture f;
  f.rows.resize(200000);  // far more than the socket buffers hold
  ControlServer server(options_for(dir), f.handlers());
  const int fd = raw_connect(server.socket_path());
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::send(fd, "trace 200\n", 10, MSG_NOSIGNAL), 10);
  for (int i = 0; i < 1000 && (i < 5 || server.client_count() > 0); ++i) server.serve_once(10ms);
  EXPECT_EQ(server.client_count(), 0u);
  ::close(fd);
  // The server is still usable afterwards.
  EXPECT_TRUE(request(server, "status").starts_with("{"));
}

TEST(ControlServer, ExtraClientsAreToldBusy) {
  TempDir dir;
  Fixture f;
  ControlServerOptions o = options_for(dir);
  o.max_clients = 1;
  o.client_timeout = 5s;
  ControlServer server(o, f.handlers());
  const int idle = raw_connect(server.socket_path());
  ASSERT_GE(idle, 0);
  for (int i = 0; i < 20 && server.client_count() == 0; ++i) server.serve_once(10ms);
  ASSERT_EQ(server.client_count(), 1u);
  EXPECT_EQ(request(server, "status"), "error: busy, too many control connections\n");
  ::close(idle);
}

TEST(ControlServer, ReplacesAStaleSocketButNotALiveOneOrAFile) {
  TempDir dir;
  Fixture f;
  const ControlServerOptions o = options_for(dir);
  {  // a socket file nobody listens on, as a crashed daemon leaves it
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, o.socket_path.c_str(), sizeof(addr.sun_path) - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
    ::close(fd);
  }
  ControlServer server(o, f.handlers());
  EXPECT_TRUE(request(server, "status").starts_with("{"));
  try {
    ControlServer second(o, f.handlers());
    FAIL() << "a second server took over a live socket";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("another process"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(request(server, "status").starts_with("{"));  // the first one still owns it

  ControlServerOptions file_opts = o;
  file_opts.socket_path = dir.file("regular-file");
  {
    std::FILE* file = std::fopen(file_opts.socket_path.c_str(), "w");
    std::fclose(file);
  }
  EXPECT_THROW(ControlServer(file_opts, f.handlers()), std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_regular_file(file_opts.socket_path));
}

TEST(ControlServer, RemovesItsSocketOnDestruction) {
  TempDir dir;
  Fixture f;
  const ControlServerOptions o = options_for(dir);
  { ControlServer server(o, f.handlers()); }
  EXPECT_FALSE(std::filesystem::exists(o.socket_path));
}

TEST(ControlServer, MissingDirectoryIsExplained) {
  Fixture f;
  ControlServerOptions o;
  o.socket_path = "/nonexistent-antisway-dir/antiswayd.sock";
  o.group = "";
  try {
    ControlServer server(o, f.handlers());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("RuntimeDirectory"), std::string::npos) << e.what();
  }
}

TEST(ControlClient, MissingSocketSaysTheDaemonIsNotRunning) {
  TempDir dir;
  try {
    control_request(dir.file("nothing.sock"), "status", 1s);
    FAIL();
  } catch (const ControlConnectionError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("antiswayd is not running or the socket path is wrong: " +
                        dir.file("nothing.sock") + ": ENOENT"),
              std::string::npos)
        << what;
  }
}

TEST(ControlClient, PermissionDeniedNamesTheGroup) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to an unprivileged user";
  TempDir dir;
  ASSERT_EQ(::chmod(dir.path().c_str(), 0755), 0);  // the directory is searchable, the socket not
  Fixture f;
  ControlServer server(options_for(dir), f.handlers());
  struct stat st {};
  ASSERT_EQ(::stat(server.socket_path().c_str(), &st), 0);
  const group* g = ::getgrgid(st.st_gid);
  ASSERT_NE(g, nullptr);
  const std::string expected_group = g->gr_name;

  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // an operator who is not in the group: nobody/nogroup
    ::close(pipe_fds[0]);
    std::string message = "no error";
    if (::setgroups(0, nullptr) == 0 && ::setgid(65534) == 0 && ::setuid(65534) == 0) {
      try {
        control_request(server.socket_path(), "status", 1s);
      } catch (const ControlConnectionError& e) {
        message = e.what();
      }
    } else {
      message = "cannot drop privileges";
    }
    (void)!::write(pipe_fds[1], message.data(), message.size());
    ::_exit(0);
  }
  ::close(pipe_fds[1]);
  std::string message;
  char buf[512];
  for (ssize_t n; (n = ::read(pipe_fds[0], buf, sizeof buf)) > 0;) message.append(buf, n);
  ::close(pipe_fds[0]);
  int wstatus = 0;
  ::waitpid(child, &wstatus, 0);
  EXPECT_NE(message.find("permission denied on " + server.socket_path()), std::string::npos)
      << message;
  EXPECT_NE(message.find("EACCES"), std::string::npos) << message;
  EXPECT_NE(message.find("members of group '" + expected_group + "'"), std::string::npos)
      << message;
}

}  // namespace
}  // namespace antisway::ctl
