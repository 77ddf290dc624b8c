#include "common/rt/process_memory.hpp"

#include <sys/resource.h>

#include <charconv>
#include <fstream>
#include <iterator>
#include <string>

namespace antisway::rt {
namespace {

PageFaults faults_of(int who) noexcept {
  rusage usage{};
  if (getrusage(who, &usage) != 0) return {};
  return {static_cast<std::int64_t>(usage.ru_minflt), static_cast<std::int64_t>(usage.ru_majflt)};
}

// The value of a "Key:   1234 kB" line in bytes, if `line` is that key's line.
bool read_kib_line(std::string_view line, std::string_view key, std::uint64_t& bytes) {
  if (line.size() <= key.size() || line.substr(0, key.size()) != key || line[key.size()] != ':') {
    return false;
  }
  std::string_view rest = line.substr(key.size() + 1);
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  std::uint64_t kib = 0;
  const auto [end, error] = std::from_chars(rest.data(), rest.data() + rest.size(), kib);
  if (error != std::errc() || end == rest.data()) return false;
  bytes = kib * 1024;
  return true;
}

}  // namespace

PageFaults thread_page_faults() noexcept { return faults_of(RUSAGE_THREAD); }
PageFaults process_page_faults() noexcept { return faults_of(RUSAGE_SELF); }

ResidentMemory parse_proc_status(std::string_view text) {
  ResidentMemory m;
  while (!text.empty()) {
    const std::size_t eol = text.find('\n');
    const std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view{} : text.substr(eol + 1);
    if (read_kib_line(line, "VmRSS", m.rss_bytes)) m.known = true;
    read_kib_line(line, "VmLck", m.locked_bytes);
  }
  return m;
}

ResidentMemory resident_memory() {
  std::ifstream in("/proc/self/status");
  if (!in) return {};
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_proc_status(text);
}

}  // namespace antisway::rt
