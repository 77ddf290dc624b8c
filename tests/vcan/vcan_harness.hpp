#pragma once
// Helpers for the vcan system tests: child processes (crane-sim, candump, cansend) started with
// posix_spawn, a candump recording into the build tree with its lines parsed, a work directory
// per test under $ANTISWAY_BINARY_DIR/tests/vcan/work (inside the VM /tmp is private, and the
// files should outlive the test for a look afterwards), and CLOCK_REALTIME, the clock of the
// kernel receive time stamps (SO_TIMESTAMPNS).

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/socketcan_bus.hpp"

extern char** environ;

namespace antisway::vcan_test {

inline const char* interface_name() {
  const char* i = std::getenv("ANTISWAY_VCAN_IFACE");
  return i && *i ? i : "vcan0";
}

inline std::string binary_dir() {
  const char* d = std::getenv("ANTISWAY_BINARY_DIR");
  return d && *d ? d : ANTISWAY_BINARY_DIR;
}

inline std::string source_dir() {
  const char* d = std::getenv("ANTISWAY_SOURCE_DIR");
  return d && *d ? d : ANTISWAY_SOURCE_DIR;
}

inline std::string crane_sim_path() { return binary_dir() + "/tools/crane_sim/crane-sim"; }

// A fresh directory for one test's files.
inline std::string work_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(binary_dir()) / "tests/vcan/work" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

inline std::uint64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

// The clock SocketCanBus's receive stamps are on (the kernel's CLOCK_REALTIME stamps converted,
// drivers/can/rx_clock.hpp), and the daemon loop's.
inline std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

inline void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A child process; killed (SIGKILL) and reaped by the destructor if still running.
class Process {
 public:
  Process() = default;
  // Starts argv[0] (searched in PATH) with stdout and stderr into `log_path` (or inherited when
  // empty). Throws std::runtime_error if it cannot be started.
  Process(const std::vector<std::string>& argv, const std::string& log_path) {
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!log_path.empty()) {
      posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
      posix_spawn_file_actions_adddup2(&actions, 1, 2);
    }
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    const int rc = posix_spawnp(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
      pid_ = -1;
      throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
    }
  }
  Process(Process&& o) noexcept : pid_(o.pid_), status_(o.status_), exited_(o.exited_) {
    o.pid_ = -1;
  }
  Process& operator=(Process&& o) noexcept {
    std::swap(pid_, o.pid_);
    std::swap(status_, o.status_);
    std::swap(exited_, o.exited_);
    return *this;
  }
  ~Process() {
    if (pid_ > 0 && running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status_, 0);
    }
  }

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
    if (r == pid_) exited_ = true;
    return !exited_;
  }
  void signal(int sig) {
    if (running()) ::kill(pid_, sig);
  }
  // Waits for the exit; returns the exit status, 128 + signal for a killed child, -1 if it was
  // still running after `timeout_ms` (then it is killed).
  int wait(int timeout_ms = 10'000) {
    for (int waited = 0; running() && waited < timeout_ms; waited += 5) sleep_ms(5);
    if (running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status_, 0);
      exited_ = true;
      return -1;
    }
    if (WIFEXITED(status_)) return WEXITSTATUS(status_);
    if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
    return -1;
  }
  // SIGTERM, then the exit status.
  int terminate(int timeout_ms = 10'000) {
    signal(SIGCONT);  // a stopped child cannot act on SIGTERM
    signal(SIGTERM);
    return wait(timeout_ms);
  }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false;
};

// Runs a command to completion; returns its exit status.
inline int run(const std::vector<std::string>& argv, const std::string& log_path = "") {
  Process p(argv, log_path);
  return p.wait(30'000);
}

// `cansend vcan0 FRAME`; returns the exit status.
inline int cansend(const std::string& frame) { return run({"cansend", interface_name(), frame}); }

// One line of `candump -L`: "(1700000000.123456) vcan0 181#3716000000000000".
struct DumpLine {
  std::uint64_t time_us = 0;
  std::string frame;  // "181#3716000000000000"
  std::string id;     // "181"
  std::string data;   // "3716000000000000" (or "R" for a remote frame)
};

// candump -L on the interface into a file of the build tree. It binds its socket some time
// after it starts, so start() probes with a frame on 0x7FF until candump has seen it, and stop()
// sends an end marker on 0x7FF and waits for it, so that every frame in between is recorded.
// Its socket gets a receive buffer of 8 MiB where it may set one (root, as in the VM): with the
// default buffer (about 200 KiB, a few hundred frames) candump was seen to miss frames (an EMCY,
// a heartbeat) while the loaded VM stalled it. It reports drops (-d); stop() fails on any, as a
// recording with a gap is not a test result.
class Candump {
 public:
  static constexpr const char* kProbe = "7FF#5052";  // "PR"
  static constexpr const char* kEnd = "7FF#454E44";  // "END"

  explicit Candump(std::string path) : path_(std::move(path)) {}
  ~Candump() {
    if (process_.running()) process_.terminate(2000);
  }

  void start() {
    std::vector<std::string> argv = {"stdbuf", "-oL", "candump", "-L", "-d"};
    if (geteuid() == 0) {
      argv.push_back("-r");
      argv.push_back("8388608");
    }
    argv.push_back(interface_name());
    process_ = Process(argv, path_);
    drivers::SocketCanBus probe(interface_name());
    for (int i = 0; i < 400; ++i) {
      probe.send(frame_7ff({0x50, 0x52}));
      sleep_ms(25);
      if (contains(std::string(interface_name()) + " " + kProbe)) return;
    }
    throw std::runtime_error("candump never saw the probe frame; log: " + read_file(path_));
  }

  // On a loaded machine candump may lag seconds behind the bus: stop() waits up to 30 s for the
  // end marker and throws if it never came or if candump dropped frames (a recording cut short
  // or with a gap is not a test result).
  void stop() {
    if (!process_.running()) return;
    drivers::SocketCanBus end(interface_name());
    end.send(frame_7ff({0x45, 0x4E, 0x44}));
    bool ended = false;
    for (int i = 0; i < 3000 && !ended; ++i) {
      ended = contains(std::string(interface_name()) + " " + kEnd);
      if (!ended) sleep_ms(10);
    }
    process_.terminate(2000);
    if (!ended) {
      throw std::runtime_error("candump did not record the end marker within 30 s: " + path_ +
                               " is incomplete");
    }
    const std::string log = read_file(path_);
    const auto drop = log.find("DROPCOUNT");
    if (drop != std::string::npos) {
      throw std::runtime_error("candump dropped frames (" +
                               log.substr(drop, log.find('\n', drop) - drop) + "): " + path_ +
                               " has gaps");
    }
  }

  // The recorded frames between the last probe and the end marker, in bus order.
  std::vector<DumpLine> lines() const {
    std::vector<DumpLine> out;
    std::istringstream in(read_file(path_));
    std::string line;
    while (std::getline(in, line)) {
      DumpLine d;
      const auto close = line.find(')');
      const auto space = line.rfind(' ');
      if (line.size() < 3 || line[0] != '(' || close == std::string::npos ||
          space == std::string::npos) {
        continue;
      }
      const std::string ts = line.substr(1, close - 1);
      const auto dot = ts.find('.');
      d.time_us = std::stoull(ts.substr(0, dot)) * 1'000'000u + std::stoull(ts.substr(dot + 1));
      d.frame = line.substr(space + 1);
      const auto hash = d.frame.find('#');
      d.id = d.frame.substr(0, hash);
      d.data = d.frame.substr(hash + 1);
      if (d.frame == kProbe) {
        out.clear();
        continue;
      }
      if (d.frame == kEnd) break;
      out.push_back(d);
    }
    // With two CPUs the kernel may hand candump an answer before the request it answers (the
    // answering process runs on the other CPU while the request is still being delivered);
    // the receive time stamps, taken when each frame entered the receive path, keep bus order.
    std::stable_sort(out.begin(), out.end(),
                     [](const DumpLine& a, const DumpLine& b) { return a.time_us < b.time_us; });
    return out;
  }

  // Only the frames with one of these identifiers ("601", "581").
  std::vector<std::string> frames_with_ids(const std::vector<std::string>& ids) const {
    std::vector<std::string> out;
    for (const DumpLine& d : lines()) {
      for (const std::string& id : ids) {
        if (d.id == id) out.push_back(d.frame);
      }
    }
    return out;
  }

  const std::string& path() const { return path_; }

 private:
  static drivers::CanFrame frame_7ff(std::initializer_list<std::uint8_t> data) {
    drivers::CanFrame f;
    f.id = 0x7FF;
    for (std::uint8_t b : data) f.data[f.len++] = b;
    return f;
  }
  bool contains(const std::string& needle) const {
    return read_file(path_).find(needle) != std::string::npos;
  }

  std::string path_;
  Process process_;
};

// Polls `done`, calling `tick` before each check, for at most timeout_ms: every millisecond with
// a `tick` (it pumps a protocol), else every 10 ms (in the emulated VM a check that asks the
// daemon for its status over the control socket costs the daemon's process a millisecond of CPU,
// and polling every millisecond made its loop late).
inline bool wait_until(const std::function<bool()>& done, int timeout_ms,
                       const std::function<void()>& tick = {}) {
  const int poll_ms = tick ? 1 : 10;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < give_up) {
    if (tick) tick();
    if (done()) return true;
    sleep_ms(poll_ms);
  }
  if (tick) tick();
  return done();
}

}  // namespace antisway::vcan_test
