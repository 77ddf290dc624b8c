#include "common/config/config_error.hpp"

#include <sstream>

namespace antisway::config {

std::string ConfigIssue::to_string() const {
  std::ostringstream s;  // not operator+: GCC 12 warns falsely (-Wrestrict) on that at -O3
  s << file;
  if (line > 0) {
    s << ':' << line;
    if (column > 0) s << ':' << column;
  }
  s << ": ";
  if (!key.empty()) s << key << ": ";
  s << message;
  return s.str();
}

static std::string join(const std::vector<ConfigIssue>& issues) {
  std::string s;
  for (const auto& i : issues) {
    if (!s.empty()) s += "\n";
    s += i.to_string();
  }
  return s;
}

ConfigError::ConfigError(std::vector<ConfigIssue> issues)
    : std::runtime_error(join(issues)), issues_(std::move(issues)) {}

}  // namespace antisway::config
