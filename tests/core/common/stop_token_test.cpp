#include "core/common/stop_token.h"

#include <gtest/gtest.h>

#include <thread>

namespace imap {
namespace {

using namespace std::chrono_literals;

TEST(StopTokenTest, DefaultTokenNeverStops) {
  const StopToken token;
  EXPECT_FALSE(token.stop_requested());
  EXPECT_EQ(token.reason(), StopReason::kNone);
  EXPECT_EQ(token.deadline(), StopToken::Clock::time_point::max());
}

TEST(StopTokenTest, FirstReasonWins) {
  StopSource source;
  const StopToken token = source.token();
  EXPECT_FALSE(token.stop_requested());
  EXPECT_TRUE(source.RequestStop(StopReason::kCancelled));
  EXPECT_FALSE(source.RequestStop(StopReason::kDisconnected));
  EXPECT_TRUE(token.stop_requested());
  EXPECT_EQ(token.reason(), StopReason::kCancelled);
}

TEST(StopTokenTest, DeadlineStopsWithDeadlineReason) {
  StopSource source(StopSource::Clock::now() + 20ms);
  const StopToken token = source.token();
  EXPECT_FALSE(token.stop_requested());
  std::this_thread::sleep_for(30ms);
  EXPECT_TRUE(token.stop_requested());
  EXPECT_EQ(token.reason(), StopReason::kDeadline);
}

TEST(StopTokenTest, PastDeadlineIsStoppedAtOnce) {
  StopSource source(StopSource::Clock::now() - 1ms);
  EXPECT_TRUE(source.token().stop_requested());
}

TEST(StopTokenTest, StopIsVisibleFromAnotherThread) {
  StopSource source;
  const StopToken token = source.token();
  std::thread t([&] { source.RequestStop(StopReason::kShutdown); });
  t.join();
  EXPECT_EQ(token.reason(), StopReason::kShutdown);
}

TEST(StopTokenTest, ReasonNames) {
  EXPECT_EQ(ToString(StopReason::kDeadline), "deadline");
  EXPECT_EQ(ToString(StopReason::kDisconnected), "disconnected");
}

}  // namespace
}  // namespace imap
