#include "core/common/rng.h"

#include <gtest/gtest.h>

#include "core/common/check.h"

namespace imap {
namespace {

TEST(RngTest, SameSeedGivesSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.Uniform();
    EXPECT_EQ(x, b.Uniform());
    differs |= (x != c.Uniform());
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, FirstDrawIsPinned) {
  // mt19937_64 is fully specified by the standard: its 10000th output for the
  // default seed is 9981545732273789042 ([rand.predef]).
  std::mt19937_64 ref;
  ref.discard(9999);
  EXPECT_EQ(ref(), 9981545732273789042ULL);
  Rng r(5489);
  EXPECT_EQ(r.Uniform(), static_cast<double>(std::mt19937_64(5489)() >> 11) * 0x1.0p-53);
}

TEST(RngTest, UniformIndexStaysInRange) {
  Rng r(1);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 3000; ++i) ++counts[r.UniformIndex(3)];
  for (int c : counts) EXPECT_GT(c, 800);
}

TEST(RngTest, DerivedStreamsDiffer) {
  EXPECT_NE(Rng::Derive(7, 0), Rng::Derive(7, 1));
  EXPECT_EQ(Rng::Derive(7, 3), Rng::Derive(7, 3));
}

TEST(CheckTest, CheckArgThrowsWithMessage) {
  try {
    IMAP_CHECK_ARG(1 > 2, "friction must be > 0, got -1");
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "friction must be > 0, got -1");
  }
}

}  // namespace
}  // namespace imap
