#include "server/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <mutex>
#include <vector>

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

TEST(WorkerPoolTest, OwnersTakeTurnsInsteadOfFirstComeFirstServed) {
  WorkerPool pool(1, 100);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> started{0};
  ASSERT_TRUE(pool.TrySubmit([&] { ++started; gate.wait(); }, 1));
  while (started.load() == 0) std::this_thread::yield();
  std::mutex mutex;
  std::vector<int> order;
  auto record = [&](int tag) {
    return [&, tag] {
      std::lock_guard lock(mutex);
      order.push_back(tag);
    };
  };
  // Owner 1 queues a long batch first; owners 2 and 3 one job each afterwards.
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(pool.TrySubmit(record(100 + i), 1));
  ASSERT_TRUE(pool.TrySubmit(record(200), 2));
  ASSERT_TRUE(pool.TrySubmit(record(300), 3));
  release.set_value();
  pool.Shutdown();
  ASSERT_EQ(order.size(), 12u);
  // Owner 1 was served last (the blocking job): owners 2 and 3 come before its next job.
  EXPECT_EQ(order[0], 200);
  EXPECT_EQ(order[1], 300);
  EXPECT_EQ(order[2], 100);
  // One owner's jobs keep their order.
  for (int i = 0; i < 10; ++i) EXPECT_EQ(order[2 + i], 100 + i);
}

TEST(WorkerPoolTest, BadSizesAreRefused) {
  EXPECT_THROW(WorkerPool(0, 1), std::invalid_argument);
  EXPECT_THROW(WorkerPool(1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace imap::server
