#include "mapping/background_fusion.h"

#include <chrono>
#include <utility>

namespace devo {

BackgroundFusion::BackgroundFusion(MapBuilder* map, size_t max_pending)
    : map_(map), max_pending_(max_pending > 0 ? max_pending : 1), thread_([this] { Run(); }) {}

BackgroundFusion::~BackgroundFusion() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void BackgroundFusion::Push(MapKeyframe keyframe) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < max_pending_ || error_ != nullptr; });
  if (error_ != nullptr) return;  // Wait reports it
  queue_.push_back(std::move(keyframe));
  changed_.notify_all();
}

void BackgroundFusion::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return (queue_.empty() && !busy_) || error_ != nullptr; });
  if (error_ != nullptr) std::rethrow_exception(error_);
}

double BackgroundFusion::fused_ms() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return fused_ms_;
}

void BackgroundFusion::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return !queue_.empty() || stop_; });
    if (queue_.empty()) return;  // stopping, everything fused
    MapKeyframe k = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    std::exception_ptr error;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      map_->Insert(k);
    } catch (...) {
      error = std::current_exception();
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    lock.lock();
    busy_ = false;
    fused_ms_ += ms;
    if (error != nullptr && error_ == nullptr) {
      error_ = error;
      queue_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace devo
