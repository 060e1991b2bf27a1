// Work done in order on a thread of its own while the caller goes on: devo run fuses final
// keyframes into the map and writes their files this way, so that neither the refinement's
// worker nor the networks' thread waits for ray casting or PNG compression.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace devo {

class BackgroundQueue {
 public:
  /// At most `max_pending` tasks wait: Push blocks beyond that, so that slow work holds back
  /// the caller, not its memory.
  explicit BackgroundQueue(size_t max_pending = 4);
  /// Runs what was pushed, then stops the thread (an error is dropped here: call Wait).
  ~BackgroundQueue();
  BackgroundQueue(const BackgroundQueue&) = delete;
  BackgroundQueue& operator=(const BackgroundQueue&) = delete;

  /// Queues a task; tasks run one at a time in the order they were pushed. After a task has
  /// thrown, later ones are dropped.
  void Push(std::function<void()> task);
  /// Returns once every task pushed so far has run; rethrows the first error a task raised.
  void Wait();
  /// Milliseconds the thread spent in tasks so far.
  double busy_ms() const;

 private:
  void Run();

  size_t max_pending_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> queue_;
  bool busy_ = false, stop_ = false;
  double busy_ms_ = 0;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace devo
