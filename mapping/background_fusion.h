// Map fusion on a thread of its own: keyframes are fused into a MapBuilder in the order they
// are given while the caller goes on (with devo run, the refinement's worker hands a final
// keyframe over and returns to the next window; the ray casting fills the time the two other
// threads wait for each other). The map is the one MapBuilder::Insert would build in the
// same order.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "mapping/map_builder.h"

namespace devo {

class BackgroundFusion {
 public:
  /// Fuses into `map` (not owned; touch it only after Wait). At most `max_pending` keyframes
  /// wait: Push blocks beyond that, so that a slow map holds back the run, not its memory.
  explicit BackgroundFusion(MapBuilder* map, size_t max_pending = 4);
  /// Fuses what was pushed, then stops the thread (an error is dropped here: call Wait).
  ~BackgroundFusion();
  BackgroundFusion(const BackgroundFusion&) = delete;
  BackgroundFusion& operator=(const BackgroundFusion&) = delete;

  /// Queues a keyframe (its images are shared, so they must not change afterwards).
  void Push(MapKeyframe keyframe);
  /// Returns once every keyframe pushed so far is fused; rethrows the first error an insert
  /// raised (later keyframes are then not fused).
  void Wait();
  /// Milliseconds spent fusing so far (the thread's own time in MapBuilder::Insert).
  double fused_ms() const;

 private:
  void Run();

  MapBuilder* map_;
  size_t max_pending_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<MapKeyframe> queue_;
  bool busy_ = false, stop_ = false;
  double fused_ms_ = 0;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace devo
