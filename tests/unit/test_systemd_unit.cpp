// systemd/antiswayd.service passes `systemd-analyze verify` without a warning, has the settings
// issue 4 asks for, and scores "OK" in `systemd-analyze security --offline`.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kUnitPath = std::string(ANTISWAY_SOURCE_DIR) + "/systemd/antiswayd.service";
constexpr const char* kInstalledBinary = "/usr/bin/antiswayd";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CommandResult {
  int exit_status = -1;
  std::string output;  // stdout and stderr
};

CommandResult run(const std::string& command) {
  CommandResult r;
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool have_systemd_analyze() { return run("command -v systemd-analyze").exit_status == 0; }

// The unit in a temp dir, with ExecStart pointing at a binary that exists here (verify checks it).
class UnitCopy {
 public:
  explicit UnitCopy(const std::string& extra_service_lines = "") {
    std::string unit = read_file(kUnitPath);
    const std::string built = std::string(ANTISWAY_BINARY_DIR) + "/daemon/antiswayd";
    const std::string stub = fs::exists(built) ? built : "/bin/true";
    for (std::size_t at; (at = unit.find(kInstalledBinary)) != std::string::npos;) {
      unit.replace(at, std::string(kInstalledBinary).size(), stub);
    }
    if (!extra_service_lines.empty()) {
      unit.replace(unit.find("[Install]"), 9, extra_service_lines + "\n[Install]");
    }
    std::string templ = (fs::temp_directory_path() / "antisway-unit-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp");
    dir_ = templ;
    std::ofstream(path()) << unit;
  }
  ~UnitCopy() { fs::remove_all(dir_); }
  std::string path() const { return (dir_ / "antiswayd.service").string(); }

 private:
  fs::path dir_;
};

// Key -> values of the [Service] section (a key may repeat).
std::multimap<std::string, std::string> service_section() {
  std::multimap<std::string, std::string> keys;
  std::istringstream in(read_file(kUnitPath));
  std::string section;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line;
      continue;
    }
    const std::size_t eq = line.find('=');
    if (section == "[Service]" && eq != std::string::npos) {
      keys.emplace(line.substr(0, eq), line.substr(eq + 1));
    }
  }
  return keys;
}

std::string single(const std::multimap<std::string, std::string>& keys, const std::string& key) {
  const auto [first, last] = keys.equal_range(key);
  if (first == last) return "<missing>";
  if (std::next(first) != last) return "<repeated>";
  return first->second;
}

std::set<std::string> words(const std::string& text) {
  std::set<std::string> out;
  std::istringstream in(text);
  for (std::string w; in >> w;) out.insert(w);
  return out;
}

TEST(SystemdUnit, VerifiesWithoutWarnings) {
  if (!have_systemd_analyze()) {
    GTEST_SKIP() << "systemd-analyze not installed (Debian package: systemd)";
  }
  const UnitCopy unit;
  const CommandResult r = run("systemd-analyze verify " + unit.path());
  EXPECT_EQ(r.exit_status, 0) << r.output;
  EXPECT_EQ(r.output, "") << "systemd-analyze verify printed warnings";
}

TEST(SystemdUnit, VerifyCatchesAMistakeInTheUnit) {
  // The check above can fail: a misspelt key in the same unit is reported.
  if (!have_systemd_analyze()) GTEST_SKIP() << "systemd-analyze not installed";
  const UnitCopy unit("WatchdogSecs=2s");
  const CommandResult r = run("systemd-analyze verify " + unit.path());
  EXPECT_NE(r.output.find("Unknown key 'WatchdogSecs'"), std::string::npos) << r.output;
}

TEST(SystemdUnit, HasTheRequiredServiceSettings) {
  const auto keys = service_section();
  EXPECT_EQ(single(keys, "Type"), "notify");
  EXPECT_EQ(single(keys, "ExecStart"),
            "/usr/bin/antiswayd --config /etc/antisway/antiswayd.yaml");
  EXPECT_EQ(single(keys, "WatchdogSec"), "2s");
  EXPECT_EQ(single(keys, "Restart"), "on-failure");
  EXPECT_EQ(single(keys, "User"), "antisway");
  EXPECT_EQ(single(keys, "Group"), "antisway");
  EXPECT_EQ(single(keys, "RuntimeDirectory"), "antisway");
  EXPECT_EQ(single(keys, "RuntimeDirectoryMode"), "0750");
  EXPECT_EQ(single(keys, "LimitRTPRIO"), "90");
  EXPECT_EQ(single(keys, "LimitMEMLOCK"), "infinity");
  // Only what SCHED_FIFO and mlockall need; AF_CAN raw sockets need no CAP_NET_RAW.
  const std::set<std::string> caps{"CAP_SYS_NICE", "CAP_IPC_LOCK"};
  EXPECT_EQ(words(single(keys, "AmbientCapabilities")), caps);
  EXPECT_EQ(words(single(keys, "CapabilityBoundingSet")), caps);
  EXPECT_EQ(words(single(keys, "RestrictAddressFamilies")),
            (std::set<std::string>{"AF_UNIX", "AF_CAN", "AF_NETLINK"}));
  EXPECT_NE(single(keys, "CPUAffinity"), "<missing>");
  for (const char* yes : {"NoNewPrivileges", "ProtectHome", "PrivateTmp", "ProtectKernelTunables",
                          "ProtectKernelModules", "ProtectKernelLogs", "ProtectControlGroups",
                          "RestrictNamespaces", "LockPersonality", "MemoryDenyWriteExecute"}) {
    EXPECT_EQ(single(keys, yes), "yes") << yes;
  }
  EXPECT_EQ(single(keys, "ProtectSystem"), "strict");
  EXPECT_EQ(single(keys, "SystemCallArchitectures"), "native");
  EXPECT_EQ(single(keys, "DevicePolicy"), "closed");
  EXPECT_EQ(single(keys, "DeviceAllow"), "char-gpiochip rw");
}

TEST(SystemdUnit, SecurityExposureIsLow) {
  if (!have_systemd_analyze()) GTEST_SKIP() << "systemd-analyze not installed";
  const UnitCopy unit;
  const CommandResult r =
      run("systemd-analyze security --offline=true --no-pager " + unit.path() + " | tail -n 1");
  const std::string marker = "Overall exposure level for antiswayd.service: ";
  const std::size_t at = r.output.find(marker);
  ASSERT_NE(at, std::string::npos) << r.output;
  const double exposure = std::strtod(r.output.c_str() + at + marker.size(), nullptr);
  // The scale runs from 0 (locked down) to 10 (unprotected). With systemd 252 this unit scores
  // 2.0 ("OK") and a bare [Service] ExecStart=/bin/true scores 9.6 ("UNSAFE").
  EXPECT_LE(exposure, 3.0) << r.output;
}

}  // namespace
