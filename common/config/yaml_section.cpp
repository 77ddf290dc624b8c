#include "common/config/yaml_section.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace antisway::config {

void IssueLog::add(const YAML::Node& at, const std::string& key, const std::string& message) {
  const YAML::Mark m = at.IsDefined() ? at.Mark() : YAML::Mark::null_mark();
  add(m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0, key, message);
}

void IssueLog::add(int line, int column, const std::string& key, const std::string& message) {
  issues_.push_back(ConfigIssue{file_, line, column, key, message});
}

void IssueLog::throw_if_any() const {
  if (!issues_.empty()) throw ConfigError(issues_);
}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_exclusive ? !(v > min) : !(v >= min)) return false;
  if (max_exclusive ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  std::ostringstream s;
  const bool has_min = std::isfinite(min), has_max = std::isfinite(max);
  if (has_min && has_max) {
    s << "in " << (min_exclusive ? "(" : "[") << min << ", " << max << (max_exclusive ? ")" : "]");
  } else if (has_min) {
    s << (min_exclusive ? "> " : ">= ") << min;
  } else if (has_max) {
    s << (max_exclusive ? "< " : "<= ") << max;
  } else {
    s << "finite";
  }
  return s.str();
}

Section::Section(IssueLog& log, YAML::Node node, std::string path)
    : log_(&log), node_(std::move(node)), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    log_->add(node_, path_.empty() ? "(top level)" : path_, "expected a mapping of keys to values");
    node_ = YAML::Node();
  }
}

std::string Section::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

// Through a const node: a non-const operator[] could insert the key.
YAML::Node Section::lookup(const std::string& key) const {
  const YAML::Node& n = node_;
  YAML::Node v = n[key];
  // A missing key yields an invalid ("zombie") node on which most calls throw: replace it.
  return v.IsDefined() ? v : YAML::Node(YAML::NodeType::Undefined);
}

bool Section::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

YAML::Node Section::scalar(const std::string& key) {
  if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  consumed_.push_back(key);
  YAML::Node v = lookup(key);
  if (!v.IsDefined()) return v;
  if (!v.IsScalar()) {
    log_->add(v, key_path(key),
              "expected a single value, found a " + std::string(v.IsMap()        ? "mapping"
                                                                : v.IsSequence() ? "list"
                                                                                 : "null"));
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return v;
}

bool Section::number(const std::string& key, double& value, Range range) {
  YAML::Node v = scalar(key);
  if (!v.IsDefined()) return false;
  double parsed = 0.0;
  try {
    parsed = v.as<double>();
  } catch (const YAML::Exception&) {
    log_->add(v, key_path(key), "expected a number, found '" + v.Scalar() + "'");
    return false;
  }
  if (!range.contains(parsed)) {
    log_->add(v, key_path(key),
              "value " + v.Scalar() + " is out of range: must be " + range.describe());
    return false;
  }
  value = parsed;
  return true;
}

bool Section::integer(const std::string& key, int& value, Range range) {
  YAML::Node v = scalar(key);
  if (!v.IsDefined()) return false;
  int parsed = 0;
  try {
    parsed = v.as<int>();
  } catch (const YAML::Exception&) {
    log_->add(v, key_path(key), "expected an integer, found '" + v.Scalar() + "'");
    return false;
  }
  if (!range.contains(parsed)) {
    log_->add(v, key_path(key),
              "value " + v.Scalar() + " is out of range: must be " + range.describe());
    return false;
  }
  value = parsed;
  return true;
}

bool Section::boolean(const std::string& key, bool& value) {
  YAML::Node v = scalar(key);
  if (!v.IsDefined()) return false;
  try {
    value = v.as<bool>();
  } catch (const YAML::Exception&) {
    log_->add(v, key_path(key), "expected true or false, found '" + v.Scalar() + "'");
    return false;
  }
  return true;
}

bool Section::text(const std::string& key, std::string& value) {
  YAML::Node v = scalar(key);
  if (!v.IsDefined()) return false;
  value = v.Scalar();
  return true;
}

bool Section::choice(const std::string& key, const std::vector<std::string>& choices, int& value) {
  YAML::Node v = scalar(key);
  if (!v.IsDefined()) return false;
  const auto it = std::find(choices.begin(), choices.end(), v.Scalar());
  if (it == choices.end()) {
    std::string all;
    for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
    log_->add(v, key_path(key), "'" + v.Scalar() + "' is not one of: " + all);
    return false;
  }
  value = static_cast<int>(it - choices.begin());
  return true;
}

Section Section::child(const std::string& key, bool required) {
  if (node_.IsMap()) consumed_.push_back(key);
  YAML::Node v = node_.IsMap() ? lookup(key) : YAML::Node(YAML::NodeType::Undefined);
  if (!v.IsDefined() && required) log_->add(node_, key_path(key), "required section is missing");
  return Section(*log_, v, key_path(key));
}

std::vector<Section> Section::list(const std::string& key) {
  std::vector<Section> out;
  if (!node_.IsMap()) return out;
  consumed_.push_back(key);
  YAML::Node v = lookup(key);
  if (!v.IsDefined() || v.IsNull()) return out;
  if (!v.IsSequence()) {
    log_->add(v, key_path(key), "expected a list");
    return out;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    out.emplace_back(*log_, v[i], key_path(key) + "[" + std::to_string(i) + "]");
  }
  return out;
}

void Section::finish() {
  if (!node_.IsMap()) return;
  std::string known;
  for (auto k = consumed_.begin(); k != consumed_.end(); ++k) {
    // A key read twice (a section read by two readers) is listed once.
    if (std::find(consumed_.begin(), k, *k) == k) known += (known.empty() ? "" : ", ") + *k;
  }
  // yaml-cpp keeps every pair of a mapping and answers a lookup with the first: a repeated key
  // would silently lose its second value.
  std::vector<std::pair<std::string, int>> seen;  // key, line of its first occurrence
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    const auto first =
        std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == k; });
    if (first != seen.end()) {
      log_->add(kv.first, key_path(k),
                "duplicate key (first at line " + std::to_string(first->second) +
                    "; only that one would be used)");
      continue;
    }
    seen.emplace_back(k, kv.first.Mark().line + 1);
    if (std::find(consumed_.begin(), consumed_.end(), k) == consumed_.end()) {
      log_->add(kv.first, key_path(k), "unknown key (known keys here: " + known + ")");
    }
  }
}

void Section::error(const std::string& key, const std::string& message) {
  YAML::Node at = has(key) ? lookup(key) : node_;
  log_->add(at, key_path(key), message);
}

YAML::Node parse_file(IssueLog& log) {
  try {
    return YAML::LoadFile(log.file());
  } catch (const YAML::BadFile&) {
    log.add(0, 0, "", "cannot open the file");
  } catch (const YAML::ParserException& e) {
    log.add(e.mark.line + 1, e.mark.column + 1, "", "YAML syntax error: " + e.msg);
  }
  return YAML::Node();
}

}  // namespace antisway::config
