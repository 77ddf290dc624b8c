#pragma once

#include <yaml-cpp/yaml.h>

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/config/config_error.hpp"

namespace antisway::config {

// Collects the issues of one file while it is read, so that all of them are reported at once.
class IssueLog {
 public:
  explicit IssueLog(std::string file) : file_(std::move(file)) {}
  void add(const YAML::Node& at, const std::string& key, const std::string& message);
  void add(int line, int column, const std::string& key, const std::string& message);
  const std::string& file() const { return file_; }
  const std::vector<ConfigIssue>& issues() const { return issues_; }
  bool empty() const { return issues_.empty(); }
  void throw_if_any() const;

 private:
  std::string file_;
  std::vector<ConfigIssue> issues_;
};

// Allowed interval of a number; `exclusive` bounds reject equality.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

// A YAML mapping read strictly: every key must be consumed by the reader, each value must have the
// expected type and range, and the problems are logged with file, line, column and dotted key.
// Keys that are absent keep the caller's default.
class Section {
 public:
  Section(IssueLog& log, YAML::Node node, std::string path);

  bool has(const std::string& key) const;
  // Each reads `key` into `value` when present; returns true when a valid value was read.
  bool number(const std::string& key, double& value, Range range = Range::any());
  bool integer(const std::string& key, int& value, Range range = Range::any());
  bool boolean(const std::string& key, bool& value);
  bool text(const std::string& key, std::string& value);
  // One of `choices`; value is the index into choices.
  bool choice(const std::string& key, const std::vector<std::string>& choices, int& value);
  // A nested mapping (empty Section when absent, issue logged when `required`).
  Section child(const std::string& key, bool required = false);
  // A sequence of mappings.
  std::vector<Section> list(const std::string& key);

  // Logs every key that was not read ("unknown key").
  void finish();
  // Logs a problem with `key` of this section (for checks across several keys).
  void error(const std::string& key, const std::string& message);

  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  IssueLog& log() { return *log_; }

 private:
  std::string key_path(const std::string& key) const;
  YAML::Node scalar(const std::string& key);
  YAML::Node lookup(const std::string& key) const;

  IssueLog* log_;
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> consumed_;
};

// Parses a file; syntax errors are logged (and the returned node is null).
YAML::Node parse_file(IssueLog& log);

}  // namespace antisway::config
