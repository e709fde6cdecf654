// Test helper: central finite differences against an analytic gradient, in double precision.
// Used by the nn tests only (header-only so it stays out of the library).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

namespace batchirl::nn::testing {

// For each i: (f(x + h e_i) − f(x − h e_i)) / 2h must match analytic[i] within
// tol·max(1, |analytic[i]|). With h = 1e-6 in double the truncation error is ~1e-12 and the
// rounding error ~1e-10, so tol = 1e-6 catches any wrong term while never flaking.
inline void expect_gradient(const std::function<double()>& f, double* x, const double* analytic,
                            long n, const std::string& what, double tol = 1e-6, double h = 1e-6) {
  int reported = 0;
  for (long i = 0; i < n; ++i) {
    const double saved = x[i];
    x[i] = saved + h;
    const double up = f();
    x[i] = saved - h;
    const double down = f();
    x[i] = saved;
    const double numeric = (up - down) / (2 * h);
    const double bound = tol * std::max(1.0, std::abs(analytic[i]));
    if (std::abs(numeric - analytic[i]) > bound && reported++ < 5)
      ADD_FAILURE() << what << "[" << i << "]: analytic " << analytic[i] << " vs numeric "
                    << numeric;
  }
}

}  // namespace batchirl::nn::testing
