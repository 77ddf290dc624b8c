// What antiswayd and antiswayd-sim share on their command lines (CLI11), their logger and the
// last-resort error handling around a run. Header-only: CLI11 is header-only too.
#pragma once

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <functional>
#include <optional>
#include <string>

#include "common/config/config_error.hpp"

namespace antisway::app {

struct RunCommandLine {
  std::string config_path;
  std::string out_dir;
  std::optional<double> duration_s;
  std::string control_socket;

  void add_to(CLI::App& app, const std::string& out_help) {
    app.add_option("--config", config_path, "the daemon's YAML configuration")->required();
    app.add_option("--out", out_dir, out_help);
    duration_ = app.add_option("--duration", duration_value_s_,
                               "run S seconds of loop time, then stop as on SIGTERM")
                    ->check(CLI::PositiveNumber);
    app.add_option("--control-socket", control_socket,
                   "instead of the configuration's control.socket");
  }
  // After a successful parse: --duration given or not.
  void finish() {
    if (duration_ && duration_->count() > 0) duration_s = duration_value_s_;
  }

 private:
  double duration_value_s_ = 0.0;
  CLI::Option* duration_ = nullptr;
};

// Parses argv; an exit code when the program must end now (--help, --version: 0, as CLI11
// prints them; a usage error: 2, with CLI11's message naming the option).
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

// Log lines "HH:MM:SS.mmm antiswayd level: text" on stderr (journald adds its own time).
inline void use_stderr_logger() {
  auto logger = spdlog::stderr_color_mt("antiswayd");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%H:%M:%S.%e antiswayd %l: %v");
}

inline void print_config_error(const char* program, const std::string& path,
                               const config::ConfigError& e) {
  std::fprintf(stderr, "%s: %s: %zu error(s):\n", program, path.c_str(), e.issues().size());
  for (const auto& issue : e.issues()) std::fprintf(stderr, "  %s\n", issue.to_string().c_str());
}

// An exception that escapes the run is logged and exits 1.
inline int run_guarded(const std::function<int()>& run) {
  try {
    return run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace antisway::app
