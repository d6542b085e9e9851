#include "common/rng.h"

#include <gtest/gtest.h>

namespace surgym::common {
namespace {

TEST(RngTest, SameSeedSameStreamAndUniformInRange) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
  EXPECT_NE(a.next(), c.next());
  double mean = 0;
  for (int i = 0; i < 10000; ++i) mean += a.normal() / 10000;
  EXPECT_NEAR(mean, 0.0, 0.05);
}

}  // namespace
}  // namespace surgym::common
