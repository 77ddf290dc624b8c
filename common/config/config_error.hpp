#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace antisway::config {

// One thing wrong with a configuration file, located as precisely as the YAML allows.
struct ConfigIssue {
  std::string file;
  int line = 0;     // 1-based; 0 when unknown
  int column = 0;   // 1-based; 0 when unknown
  std::string key;  // dotted path, e.g. "mpc.control_horizon"
  std::string message;

  std::string to_string() const;  // "file:line:column: key: message"
};

// Thrown by the loaders with every issue found, not only the first.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<ConfigIssue> issues);
  const std::vector<ConfigIssue>& issues() const { return issues_; }

 private:
  std::vector<ConfigIssue> issues_;
};

}  // namespace antisway::config
