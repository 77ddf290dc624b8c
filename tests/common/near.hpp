#pragma once
// Shared by the tests that compare a run's metrics with another run's: x is near y when it is within
// abs_tol, or within rel_tol of |y|, whichever is wider. Use with EXPECT_PRED4 so a failure prints
// all four numbers.

#include <algorithm>
#include <cmath>

namespace antisway::test {

inline bool near(double x, double y, double abs_tol, double rel_tol) {
  return std::abs(x - y) <= std::max(abs_tol, rel_tol * std::abs(y));
}

}  // namespace antisway::test
