#include "core/common/progress.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace imap {
namespace {

struct Recorded {
  std::string state;
  double fraction;
  std::string message;
};

/// Records every report; due() as set by the test.
class RecordingSink final : public ProgressSink {
 public:
  bool due() const noexcept override { return due_; }
  void Report(std::string_view state, double fraction, std::string_view message) noexcept override {
    reports.push_back({std::string(state), fraction, std::string(message)});
  }
  bool due_ = true;
  std::vector<Recorded> reports;
};

TEST(ProgressTest, DefaultProgressIsDisabledAndNeverDue) {
  const Progress p;
  EXPECT_FALSE(p.enabled());
  EXPECT_FALSE(p.due());
  p.Report("x", 0.5, "nobody listens");  // no sink: nothing to crash on
  EXPECT_FALSE(p.Sub(0.2, 0.4, "s").enabled());
}

TEST(ProgressTest, ForwardsReportsClampedToTheUnitInterval) {
  RecordingSink sink;
  const Progress p(&sink);
  EXPECT_TRUE(p.enabled());
  EXPECT_TRUE(p.due());
  sink.due_ = false;
  EXPECT_FALSE(p.due());
  p.Report("a", 0.25, "m");
  p.Report("b", 3.0);
  p.Report("c", -2.0);
  p.Report("d", std::nan(""));
  ASSERT_EQ(sink.reports.size(), 4u);
  EXPECT_EQ(sink.reports[0].state, "a");
  EXPECT_EQ(sink.reports[0].message, "m");
  EXPECT_DOUBLE_EQ(sink.reports[0].fraction, 0.25);
  EXPECT_DOUBLE_EQ(sink.reports[1].fraction, 1.0);
  EXPECT_DOUBLE_EQ(sink.reports[2].fraction, 0.0);
  EXPECT_DOUBLE_EQ(sink.reports[3].fraction, 0.0);
}

TEST(ProgressTest, NestedSubRangesComposeAndTheOuterStateNameWins) {
  RecordingSink sink;
  const Progress outer = Progress(&sink).Sub(0.2, 0.6, "grasp_set");
  const Progress inner = outer.Sub(0.5, 1.0, "ignored");  // the outer name stays
  inner.Report("evaluating", 0.5, "8 of 16");
  inner.Report("evaluating", 1.0);
  outer.Report("frames", 0.0);
  ASSERT_EQ(sink.reports.size(), 3u);
  EXPECT_EQ(sink.reports[0].state, "grasp_set");
  EXPECT_EQ(sink.reports[0].message, "8 of 16");
  EXPECT_DOUBLE_EQ(sink.reports[0].fraction, 0.2 + 0.4 * (0.5 + 0.5 * 0.5));
  EXPECT_EQ(sink.reports[1].message, "evaluating");  // no message: the inner state says what runs
  EXPECT_DOUBLE_EQ(sink.reports[1].fraction, 0.6);
  EXPECT_DOUBLE_EQ(sink.reports[2].fraction, 0.2);
}

TEST(ProgressTest, SubRangeBoundsAreClampedAndOrdered) {
  RecordingSink sink;
  const Progress p = Progress(&sink).Sub(0.8, 0.3);  // hi below lo: an empty range at lo
  p.Report("s", 1.0);
  const Progress q = Progress(&sink).Sub(-1.0, 2.0);
  q.Report("s", 0.5);
  ASSERT_EQ(sink.reports.size(), 2u);
  EXPECT_DOUBLE_EQ(sink.reports[0].fraction, 0.8);
  EXPECT_DOUBLE_EQ(sink.reports[1].fraction, 0.5);
}

}  // namespace
}  // namespace imap
