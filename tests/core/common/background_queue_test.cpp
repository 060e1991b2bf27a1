#include "core/common/background_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>
#include <vector>

namespace devo {
namespace {

TEST(BackgroundQueue, RunsTasksInOrderOffTheCallersThread) {
  std::vector<int> done;  // touched only by the queue's thread until Wait returns
  std::atomic<bool> off_thread{true};
  const std::thread::id caller = std::this_thread::get_id();
  BackgroundQueue queue(2);
  for (int i = 0; i < 50; ++i) {
    queue.Push([&, i] {
      if (std::this_thread::get_id() == caller) off_thread = false;
      done.push_back(i);
    });
  }
  queue.Wait();
  ASSERT_EQ(done.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(done[static_cast<size_t>(i)], i);
  EXPECT_TRUE(off_thread);
  EXPECT_GE(queue.busy_ms(), 0.0);
}

TEST(BackgroundQueue, PushBlocksOnceMaxPendingTasksWait) {
  // The first task holds the thread; one more may wait; the third Push must block until the
  // first task is let go.
  std::promise<void> release;
  std::shared_future<void> go = release.get_future().share();
  std::atomic<int> ran{0};
  std::atomic<bool> started{false};
  BackgroundQueue queue(1);
  queue.Push([&] {
    started = true;
    go.wait();
    ++ran;
  });
  while (!started) std::this_thread::yield();  // the thread holds the first task now
  queue.Push([&] { ++ran; });
  std::atomic<bool> third_pushed{false};
  std::thread pusher([&] {
    queue.Push([&] { ++ran; });
    third_pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_FALSE(third_pushed);  // blocked: one running, one waiting
  release.set_value();
  pusher.join();
  EXPECT_TRUE(third_pushed);
  queue.Wait();
  EXPECT_EQ(ran, 3);
  EXPECT_GE(queue.busy_ms(), 40.0);  // the first task waited for the release
}

TEST(BackgroundQueue, TheFirstErrorComesBackFromWaitAndLaterTasksAreDropped) {
  std::atomic<int> ran{0};
  BackgroundQueue queue(8);
  std::promise<void> release;
  std::shared_future<void> go = release.get_future().share();
  queue.Push([&] {
    go.wait();
    throw std::runtime_error("disk full");
  });
  queue.Push([&] { ++ran; });  // queued behind the failing task: dropped
  release.set_value();
  try {
    queue.Wait();
    FAIL() << "Wait did not rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "disk full");
  }
  queue.Push([&] { ++ran; });  // refused after the error
  EXPECT_THROW(queue.Wait(), std::runtime_error);
  EXPECT_EQ(ran, 0);
}

TEST(BackgroundQueue, TheDestructorRunsWhatWasPushed) {
  std::atomic<int> ran{0};
  {
    BackgroundQueue queue(4);
    for (int i = 0; i < 4; ++i) {
      queue.Push([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        ++ran;
      });
    }
  }
  EXPECT_EQ(ran, 4);
}

}  // namespace
}  // namespace devo
