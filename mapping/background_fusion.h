// Map fusion on a thread of its own: keyframes are fused into a MapBuilder in the order they
// are given while the caller goes on (with devo run, the refinement's worker hands a final
// keyframe over and returns to the next window; the ray casting fills the time the two other
// threads wait for each other). The map is the one MapBuilder::Insert would build in the
// same order.
#pragma once

#include <cstddef>
#include <utility>

#include "core/common/background_queue.h"
#include "mapping/map_builder.h"

namespace devo {

class BackgroundFusion {
 public:
  /// Fuses into `map` (not owned; touch it only after Wait). At most `max_pending` keyframes
  /// wait: Push blocks beyond that, so that a slow map holds back the run, not its memory.
  explicit BackgroundFusion(MapBuilder* map, size_t max_pending = 4)
      : map_(map), queue_(max_pending) {}

  /// Queues a keyframe (its images are shared, so they must not change afterwards).
  void Push(MapKeyframe keyframe) {
    queue_.Push([map = map_, k = std::move(keyframe)] { map->Insert(k); });
  }
  /// Returns once every keyframe pushed so far is fused; rethrows the first error an insert
  /// raised (later keyframes are then not fused).
  void Wait() { queue_.Wait(); }
  /// Milliseconds spent fusing so far (the thread's own time in MapBuilder::Insert).
  double fused_ms() const { return queue_.busy_ms(); }

 private:
  MapBuilder* map_;
  BackgroundQueue queue_;
};

}  // namespace devo
