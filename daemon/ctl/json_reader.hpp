// A minimal JSON reader for the control protocol's replies (RFC 8259; no library dependency).
// Numbers keep their text so that 64-bit integers are read exactly.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace antisway::ctl {

class JsonValue {
 public:
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };

  // Throws std::runtime_error with the byte offset of the first error.
  static JsonValue parse(std::string_view text);

  Kind kind() const noexcept { return kind_; }
  // Typed access; `what` names the value in the error message ("loop.ticks").
  bool as_bool(std::string_view what) const;
  std::int64_t as_int64(std::string_view what) const;
  std::uint64_t as_uint64(std::string_view what) const;
  double as_double(std::string_view what) const;
  const std::string& as_string(std::string_view what) const;
  const std::vector<JsonValue>& as_array(std::string_view what) const;
  // Member of an object; throws naming `what`.key when absent.
  const JsonValue& at(std::string_view key, std::string_view what) const;
  bool contains(std::string_view key) const;

 private:
  friend class JsonParser;
  Kind kind_ = Kind::kNull;
  bool bool_ = false;
  std::string text_;  // string value, or the number's literal text
  std::vector<JsonValue> array_;
  std::map<std::string, JsonValue, std::less<>> object_;
};

}  // namespace antisway::ctl
