#include "server/progress.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

namespace imap::server {
namespace {

using nlohmann::json;
using Clock = ProgressReporter::Clock;
using std::chrono::milliseconds;

/// A reporter on a clock the test moves, recording what it sends.
struct Fixture {
  Clock::time_point now = Clock::time_point{} + std::chrono::hours(1);
  Clock::time_point start = now;
  std::vector<json> sent;
  ProgressReporter reporter{json(7), [this](json n) { sent.push_back(std::move(n)); }, start, kProgressInterval,
                            [this] { return now; }};
  void Advance(int ms) { now += milliseconds(ms); }
};

TEST(ProgressReporterTest, SendsAJsonRpcNotificationAddressedToTheRequest) {
  Fixture f;
  f.Advance(12);
  f.reporter.Report("cutting", 0.25, "3 cuts");
  ASSERT_EQ(f.sent.size(), 1u);
  const json& n = f.sent[0];
  EXPECT_EQ(n["jsonrpc"], "2.0");
  EXPECT_EQ(n["method"], "Progress");
  EXPECT_FALSE(n.contains("id"));  // a notification
  EXPECT_EQ(n["params"]["id"], 7);
  EXPECT_EQ(n["params"]["state"], "cutting");
  EXPECT_DOUBLE_EQ(n["params"]["fraction"].get<double>(), 0.25);
  EXPECT_EQ(n["params"]["message"], "3 cuts");
  EXPECT_DOUBLE_EQ(n["params"]["elapsed_ms"].get<double>(), 12.0);
  EXPECT_EQ(f.reporter.sent(), 1);
}

TEST(ProgressReporterTest, DropsReportsWithin100MsOfTheLastNotification) {
  Fixture f;
  f.reporter.Report("a", 0.1, "");
  EXPECT_FALSE(f.reporter.due());
  for (int i = 0; i < 9; ++i) {
    f.Advance(10);  // 10 .. 90 ms: throttled
    f.reporter.Report("b", 0.2, "");
  }
  EXPECT_EQ(f.sent.size(), 1u);
  f.Advance(9);  // 99 ms
  EXPECT_FALSE(f.reporter.due());
  f.reporter.Report("c", 0.3, "");
  EXPECT_EQ(f.sent.size(), 1u);
  f.Advance(1);  // 100 ms: due again
  EXPECT_TRUE(f.reporter.due());
  f.reporter.Report("d", 0.4, "");
  ASSERT_EQ(f.sent.size(), 2u);
  EXPECT_EQ(f.sent[1]["params"]["state"], "d");  // the report made then, not a stored earlier one
  EXPECT_DOUBLE_EQ(f.sent[1]["params"]["elapsed_ms"].get<double>() - f.sent[0]["params"]["elapsed_ms"].get<double>(),
                   100.0);
}

TEST(ProgressReporterTest, FractionIsClampedAndNeverDecreases) {
  Fixture f;
  const std::vector<double> reported = {0.5, 0.3, -1.0, std::nan(""), 0.7, 1.7, 0.2};
  const std::vector<double> expected = {0.5, 0.5, 0.5, 0.5, 0.7, 1.0, 1.0};
  for (double x : reported) {
    f.reporter.Report("s", x, "");
    f.Advance(100);
  }
  ASSERT_EQ(f.sent.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_DOUBLE_EQ(f.sent[i]["params"]["fraction"].get<double>(), expected[i]) << "report " << i;
}

TEST(ProgressReporterTest, SendsNothingOnceDisabled) {
  Fixture f;
  f.reporter.Report("a", 0.1, "");
  f.reporter.Disable();
  f.Advance(1000);
  EXPECT_FALSE(f.reporter.due());
  f.reporter.Report("b", 0.9, "");
  EXPECT_EQ(f.sent.size(), 1u);
  EXPECT_EQ(f.reporter.sent(), 1);
}

TEST(ProgressReporterTest, ConcurrentReportersNeverBurst) {
  // Real time: four threads report as fast as they can for 350 ms.
  std::mutex mutex;
  std::vector<json> sent;
  const auto start = Clock::now();
  ProgressReporter reporter(
      json("r"),
      [&](json n) {
        std::lock_guard<std::mutex> lock(mutex);
        sent.push_back(std::move(n));
      },
      start);
  std::atomic<long> reports{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      while (Clock::now() - start < milliseconds(350)) {
        reporter.Report("spin", 0.001 * static_cast<double>(reports.fetch_add(1) % 1000), t % 2 ? "odd" : "even");
      }
    });
  }
  for (auto& th : threads) th.join();
  reporter.Disable();
  EXPECT_GT(reports.load(), 1000);
  ASSERT_GE(sent.size(), 2u);
  EXPECT_LE(sent.size(), 4u);  // at 0, >= 100, >= 200, >= 300 ms
  for (std::size_t i = 1; i < sent.size(); ++i) {
    const double gap = sent[i]["params"]["elapsed_ms"].get<double>() - sent[i - 1]["params"]["elapsed_ms"].get<double>();
    EXPECT_GE(gap, 100.0) << "notification " << i;
    EXPECT_GE(sent[i]["params"]["fraction"].get<double>(), sent[i - 1]["params"]["fraction"].get<double>());
  }
}

TEST(ProgressReporterTest, ProgressViewMapsSubRangesIntoTheReporter) {
  Fixture f;
  const Progress p = f.reporter.progress();
  EXPECT_TRUE(p.enabled());
  const Progress sub = p.Sub(0.5, 0.75, "grasp_set");
  sub.Report("evaluating", 0.5, "");
  ASSERT_EQ(f.sent.size(), 1u);
  EXPECT_EQ(f.sent[0]["params"]["state"], "grasp_set");
  EXPECT_EQ(f.sent[0]["params"]["message"], "evaluating");  // the inner state, as it had no message
  EXPECT_DOUBLE_EQ(f.sent[0]["params"]["fraction"].get<double>(), 0.625);
}

}  // namespace
}  // namespace imap::server
