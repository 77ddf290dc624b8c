// Client side of the control socket (used by antiswayctl and the tests): one request, one reply.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>
#include <string_view>

namespace antisway::ctl {

inline constexpr const char* kDefaultSocketPath = "/run/antisway/antiswayd.sock";

// The daemon could not be reached or did not answer; what() says why and what to do.
class ControlConnectionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sends `request` (a newline is appended) and returns the whole reply, read until the server
// closes the connection. `timeout` bounds each wait for the daemon (connect, send, each read).
// Throws ControlConnectionError. An "error: ..." reply is returned as is: see is_error_reply().
std::string control_request(const std::string& socket_path, std::string_view request,
                            std::chrono::milliseconds timeout);

inline bool is_error_reply(std::string_view reply) { return reply.starts_with("error: "); }

}  // namespace antisway::ctl
