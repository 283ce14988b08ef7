#include "server/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>

namespace imap::server {
namespace {

TEST(WorkerPoolTest, RefusesWhenTheQueueIsFull) {
  WorkerPool pool(1, 2);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> started{0};
  ASSERT_TRUE(pool.TrySubmit([&] { ++started; gate.wait(); }));
  while (started.load() == 0) std::this_thread::yield();  // the worker holds job 1
  EXPECT_TRUE(pool.TrySubmit([] {}));
  EXPECT_TRUE(pool.TrySubmit([] {}));
  EXPECT_EQ(pool.queued(), 2u);
  EXPECT_EQ(pool.active(), 1);
  EXPECT_FALSE(pool.TrySubmit([] {}));  // full: refused at once, never blocks
  release.set_value();
}

TEST(WorkerPoolTest, ShutdownRunsQueuedJobs) {
  std::atomic<int> done{0};
  {
    WorkerPool pool(2, 100);
    for (int i = 0; i < 50; ++i) ASSERT_TRUE(pool.TrySubmit([&] { ++done; }));
    pool.Shutdown();
    EXPECT_FALSE(pool.TrySubmit([] {}));
  }
  EXPECT_EQ(done.load(), 50);
}

TEST(WorkerPoolTest, BadSizesAreRefused) {
  EXPECT_THROW(WorkerPool(0, 1), std::invalid_argument);
  EXPECT_THROW(WorkerPool(1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace imap::server
