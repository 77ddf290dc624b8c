#include "daemon/ctl/json_reader.hpp"

#include <charconv>
#include <stdexcept>
#include <string>

namespace antisway::ctl {
namespace {

const char* kind_name(JsonValue::Kind kind) {
  switch (kind) {
    case JsonValue::Kind::kNull:
      return "null";
    case JsonValue::Kind::kBool:
      return "a boolean";
    case JsonValue::Kind::kNumber:
      return "a number";
    case JsonValue::Kind::kString:
      return "a string";
    case JsonValue::Kind::kArray:
      return "an array";
    case JsonValue::Kind::kObject:
      return "an object";
  }
  return "?";
}

[[noreturn]] void type_error(std::string_view what, const char* expected, JsonValue::Kind got) {
  throw std::runtime_error("JSON: " + std::string(what) + " should be " + expected + ", is " +
                           kind_name(got));
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

}  // namespace

class JsonParser {
 public:
  explicit JsonParser(std::string_view text) : text_(text) {}

  JsonValue parse_document() {
    JsonValue v = parse_value(0);
    skip_space();
    if (pos_ != text_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 32;

  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("JSON: " + why + " at byte " + std::to_string(pos_));
  }
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  void expect_word(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word) fail("invalid literal");
    pos_ += word.size();
  }

  JsonValue parse_value(int depth) {
    if (depth > kMaxDepth) fail("nesting too deep");
    skip_space();
    JsonValue v;
    const char c = peek();
    if (c == '{') {
      v.kind_ = JsonValue::Kind::kObject;
      ++pos_;
      skip_space();
      if (peek() == '}') {
        ++pos_;
        return v;
      }
      for (;;) {
        skip_space();
        std::string key = parse_string();
        skip_space();
        expect(':');
        v.object_.insert_or_assign(std::move(key), parse_value(depth + 1));
        skip_space();
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect('}');
        return v;
      }
    }
    if (c == '[') {
      v.kind_ = JsonValue::Kind::kArray;
      ++pos_;
      skip_space();
      if (peek() == ']') {
        ++pos_;
        return v;
      }
      for (;;) {
        v.array_.push_back(parse_value(depth + 1));
        skip_space();
        if (peek() == ',') {
          ++pos_;
          continue;
        }
        expect(']');
        return v;
      }
    }
    if (c == '"') {
      v.kind_ = JsonValue::Kind::kString;
      v.text_ = parse_string();
      return v;
    }
    if (c == 't' || c == 'f') {
      v.kind_ = JsonValue::Kind::kBool;
      v.bool_ = c == 't';
      expect_word(c == 't' ? "true" : "false");
      return v;
    }
    if (c == 'n') {
      expect_word("null");
      return v;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      v.kind_ = JsonValue::Kind::kNumber;
      const std::size_t start = pos_;
      if (peek() == '-') ++pos_;
      auto digits = [&] {
        const std::size_t from = pos_;
        while (peek() >= '0' && peek() <= '9') ++pos_;
        if (pos_ == from) fail("digit expected in number");
      };
      digits();
      if (peek() == '.') {
        ++pos_;
        digits();
      }
      if (peek() == 'e' || peek() == 'E') {
        ++pos_;
        if (peek() == '+' || peek() == '-') ++pos_;
        digits();
      }
      v.text_ = std::string(text_.substr(start, pos_ - start));
      return v;
    }
    fail("value expected");
  }

  std::uint32_t parse_hex4() {
    if (pos_ + 4 > text_.size()) fail("truncated \\u escape");
    std::uint32_t value = 0;
    const auto [end, ec] = std::from_chars(text_.data() + pos_, text_.data() + pos_ + 4, value, 16);
    if (ec != std::errc() || end != text_.data() + pos_ + 4) fail("invalid \\u escape");
    pos_ += 4;
    return value;
  }

  std::string parse_string() {
    expect('"');
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail("unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) fail("unterminated string");
      const char e = text_[pos_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          std::uint32_t cp = parse_hex4();
          if (cp >= 0xD800 && cp < 0xDC00) {  // high surrogate: a low one must follow
            if (text_.substr(pos_, 2) != "\\u") fail("lone surrogate in \\u escape");
            pos_ += 2;
            const std::uint32_t low = parse_hex4();
            if (low < 0xDC00 || low >= 0xE000) fail("invalid surrogate pair");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp < 0xE000) {
            fail("lone surrogate in \\u escape");
          }
          append_utf8(out, cp);
          break;
        }
        default:
          fail("invalid escape");
      }
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

JsonValue JsonValue::parse(std::string_view text) { return JsonParser(text).parse_document(); }

bool JsonValue::as_bool(std::string_view what) const {
  if (kind_ != Kind::kBool) type_error(what, "a boolean", kind_);
  return bool_;
}

namespace {
template <typename Int>
Int parse_integer(const std::string& text, std::string_view what, JsonValue::Kind kind) {
  if (kind != JsonValue::Kind::kNumber) type_error(what, "an integer", kind);
  Int value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw std::runtime_error("JSON: " + std::string(what) + " should be an integer in range, is " +
                             text);
  }
  return value;
}
}  // namespace

std::int64_t JsonValue::as_int64(std::string_view what) const {
  return parse_integer<std::int64_t>(text_, what, kind_);
}
std::uint64_t JsonValue::as_uint64(std::string_view what) const {
  return parse_integer<std::uint64_t>(text_, what, kind_);
}
double JsonValue::as_double(std::string_view what) const {
  if (kind_ != Kind::kNumber) type_error(what, "a number", kind_);
  double value = 0;
  const auto [end, ec] = std::from_chars(text_.data(), text_.data() + text_.size(), value);
  if (ec != std::errc() || end != text_.data() + text_.size()) {
    throw std::runtime_error("JSON: " + std::string(what) +
                             " is not a representable number: " + text_);
  }
  return value;
}
const std::string& JsonValue::as_string(std::string_view what) const {
  if (kind_ != Kind::kString) type_error(what, "a string", kind_);
  return text_;
}
const std::vector<JsonValue>& JsonValue::as_array(std::string_view what) const {
  if (kind_ != Kind::kArray) type_error(what, "an array", kind_);
  return array_;
}
const JsonValue& JsonValue::at(std::string_view key, std::string_view what) const {
  if (kind_ != Kind::kObject) type_error(what, "an object", kind_);
  const auto it = object_.find(key);
  if (it == object_.end()) {
    throw std::runtime_error(
        "JSON: missing key " +
        (what.empty() ? std::string(key) : std::string(what) + "." + std::string(key)));
  }
  return it->second;
}
bool JsonValue::contains(std::string_view key) const {
  return kind_ == Kind::kObject && object_.find(key) != object_.end();
}

}  // namespace antisway::ctl
