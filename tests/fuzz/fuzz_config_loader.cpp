// Fuzz target: YAML text into the daemon's configuration loader. The text is handed over as a
// file (an anonymous memfd, named through /proc/self/fd, so nothing is written to disk and runs
// in parallel do not collide). The loader must either return a configuration or throw
// ConfigError with at least one issue naming the file; any other exception escaping it (a
// yaml-cpp conversion error, std::out_of_range, ...) is a bug and aborts, so libFuzzer keeps the
// input.

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "common/config/config_error.hpp"
#include "daemon/config/daemon_config.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

// One memfd for the whole run: truncated and rewritten for each input.
int input_fd() {
  static const int fd = [] {
    const int f = memfd_create("fuzz_config_loader", 0);
    if (f < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    return f;
  }();
  return fd;
}

void write_input(int fd, const std::uint8_t* data, std::size_t size) {
  FUZZ_CHECK(ftruncate(fd, 0) == 0);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    FUZZ_CHECK(n > 0);
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;  // configurations are small; long inputs only slow the search
  const int fd = input_fd();
  write_input(fd, data, size);
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    const antisway::config::DaemonConfig config = antisway::config::load_daemon_config(path);
    // What loaded is usable: the values the RT loop divides by are positive.
    FUZZ_CHECK(config.can.sync_period_s > 0.0);
    FUZZ_CHECK(config.controller.scheme.pid.period_s > 0.0);
  } catch (const antisway::config::ConfigError& e) {
    FUZZ_CHECK(!e.issues().empty());
    for (const auto& issue : e.issues()) FUZZ_CHECK(issue.file == path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "load_daemon_config threw %s (not ConfigError): %s\n", typeid(e).name(),
                 e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "load_daemon_config threw a non-std exception\n");
    std::abort();
  }
  return 0;
}
