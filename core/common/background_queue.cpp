#include "core/common/background_queue.h"

#include <chrono>
#include <utility>

namespace devo {

BackgroundQueue::BackgroundQueue(size_t max_pending)
    : max_pending_(max_pending > 0 ? max_pending : 1), thread_([this] { Run(); }) {}

BackgroundQueue::~BackgroundQueue() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void BackgroundQueue::Push(std::function<void()> task) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < max_pending_ || error_ != nullptr; });
  if (error_ != nullptr) return;  // Wait reports it
  queue_.push_back(std::move(task));
  changed_.notify_all();
}

void BackgroundQueue::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return (queue_.empty() && !busy_) || error_ != nullptr; });
  if (error_ != nullptr) std::rethrow_exception(error_);
}

double BackgroundQueue::busy_ms() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return busy_ms_;
}

void BackgroundQueue::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return !queue_.empty() || stop_; });
    if (queue_.empty()) return;  // stopping, everything done
    std::function<void()> task = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    std::exception_ptr error;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      task();
    } catch (...) {
      error = std::current_exception();
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    task = nullptr;  // what it held goes before the caller hears it is done
    lock.lock();
    busy_ = false;
    busy_ms_ += ms;
    if (error != nullptr && error_ == nullptr) {
      error_ = error;
      queue_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace devo
