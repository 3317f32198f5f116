#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cb {
namespace {

TEST(CounterRng, SameKeySameDraw) {
  CounterRng a(7), b(7), c(8);
  EXPECT_EQ(a.Bits(1, 2, 3), b.Bits(1, 2, 3));
  EXPECT_NE(a.Bits(1, 2, 3), c.Bits(1, 2, 3));
  EXPECT_NE(a.Bits(1, 2, 3), a.Bits(1, 2, 4));
}

TEST(CounterRng, NormalHasUnitMoments) {
  CounterRng r(1);
  const int n = 200000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal(static_cast<uint64_t>(i));
    s += x;
    s2 += x * x;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  // Standard error of the mean is 1/sqrt(n) = 0.0022; of the variance about sqrt(2/n) = 0.0032.
  EXPECT_NEAR(mean, 0.0, 0.011);
  EXPECT_NEAR(var, 1.0, 0.016);
}

TEST(CounterRng, UniformInUnitInterval) {
  CounterRng r(3);
  double lo = 1, hi = 0;
  for (int i = 0; i < 10000; ++i) {
    const double u = r.Uniform(static_cast<uint64_t>(i));
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
  EXPECT_LT(lo, 0.01);
  EXPECT_GT(hi, 0.99);
}

}  // namespace
}  // namespace cb
