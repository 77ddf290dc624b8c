#pragma once
// The suite's tables: suite.csv (one row per case and scheme) and suite.md (a summary per scheme,
// then one row per case with one column per metric and scheme, the best of each metric in bold).

#include <string>
#include <vector>

#include "tools/scenario/suite.hpp"

namespace antisway::scenario {

std::string suite_csv(const SuiteResult& r);
std::string suite_markdown(const SuiteResult& r);

// The cases to plot: for each scheme its case of the largest residual swing (mm), then for each
// scheme its case of the largest swing after the stop ("never at rest" first), up to `count`
// distinct cases. Indices into r.cases.
std::vector<std::size_t> worst_cases(const SuiteResult& r, std::size_t count);

// Writes `text` to `path`; throws std::runtime_error naming the file.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace antisway::scenario
