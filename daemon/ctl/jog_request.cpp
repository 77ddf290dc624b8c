#include "daemon/ctl/jog_request.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace antisway::ctl {

namespace {

std::vector<std::string_view> words(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < text.size() && text[i] != ' ' && text[i] != '\t') ++i;
    if (i > start) out.push_back(text.substr(start, i - start));
  }
  return out;
}

bool number(std::string_view text, double& value) {
  const char* first = text.data();
  if (!text.empty() && text.front() == '+') ++first;  // from_chars takes no '+'
  const auto [end, ec] = std::from_chars(first, text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && std::isfinite(value);
}

std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 40)) out += c >= 0x20 && c < 0x7F ? c : '?';
  return out;
}

std::string limit_text(const char* what, double max, const char* unit) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "%s must be above 0 and at most %g %s", what, max, unit);
  return buffer;
}

}  // namespace

std::variant<JogCommand, std::string> parse_jog_arguments(std::string_view arguments,
                                                          const JogLimits& limits) {
  const std::vector<std::string_view> w = words(arguments);
  if (w.size() != 3) {
    return std::string("jog needs AXIS SPEED_MPS DISTANCE_M, e.g. 'jog trolley 0.05 0.05'");
  }
  JogCommand c;
  c.axis = std::string(w[0]);
  if (c.axis != "trolley") {
    return "unknown axis '" + printable(w[0]) + "' (this daemon drives: trolley)";
  }
  if (!number(w[1], c.speed_mps)) return "jog speed '" + printable(w[1]) + "' is not a number";
  if (!number(w[2], c.distance_m)) {
    return "jog distance '" + printable(w[2]) + "' is not a number";
  }
  if (c.speed_mps == 0.0 || std::abs(c.speed_mps) > limits.max_speed_mps) {
    return limit_text("the jog's |speed|", limits.max_speed_mps, "m/s");
  }
  if (!(c.distance_m > 0.0) || c.distance_m > limits.max_distance_m) {
    return limit_text("the jog's distance", limits.max_distance_m, "m");
  }
  return c;
}

}  // namespace antisway::ctl
