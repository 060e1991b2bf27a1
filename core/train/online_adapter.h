// Online adaptation (`devo run --adapt online`): a worker thread fine-tunes a copy of the
// networks on the sequence's recent frames with the training objective (no ground truth) while
// the tracker goes on with the weights it has; at fixed frames the tracker takes the finished
// update's weights and the next update starts. Fixed swap frames make a run deterministic (the
// tracker waits at a swap frame for an update that is not done), and the state (the weights in
// use, Adam's moments, the buffer's frames, the update in flight) lets --resume continue
// exactly.
//
// Each update's weights keep the metric scale of those they replace: metres_per_unit is
// multiplied by the median ratio, over the newest frames, of the old weights' depth to the new
// ones', so the trajectory's scale does not jump at a swap. Torch-free interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/config/run_config.h"
#include "core/geometry/pinhole_camera.h"

namespace devo {
class DepthPoseModel;
}

namespace devo::train {

struct OnlineAdaptStats {
  int64_t updates = 0;        ///< updates started
  int64_t swaps = 0;          ///< updates whose weights the tracker took
  int64_t steps = 0;          ///< optimiser steps taken (non-finite ones are skipped)
  double worker_seconds = 0;  ///< the worker's time in updates
  double wait_seconds = 0;    ///< the tracker's time waiting at swap frames
  /// The objective of each update's first step (its batch before the step), in order.
  std::vector<double> losses;
  double scale_change = 1.0;  ///< product of the swaps' scale ratios
};

class OnlineAdapter {
 public:
  /// `model_dir`: the model the run loaded (the training copy starts from it); `model` the
  /// run's inference model, whose networks and metres_per_unit the swaps replace; `camera` the
  /// sequence's intrinsics at its image size; `total_frames` the run's length: an update whose
  /// swap frame would come at or after it is not started (no frame would use its weights), 0
  /// for no end; `state_dir` where each update's worker writes its weights and Adam's state
  /// for SaveState (empty: none, and no state can be saved). Throws IoError/ConfigError as
  /// model loading does.
  OnlineAdapter(const std::filesystem::path& model_dir, const OnlineAdaptOptions& options,
                const PinholeCamera& camera, DepthPoseModel* model, size_t total_frames = 0,
                const std::filesystem::path& state_dir = {});
  ~OnlineAdapter();  ///< waits for an update in flight
  OnlineAdapter(const OnlineAdapter&) = delete;
  OnlineAdapter& operator=(const OnlineAdapter&) = delete;

  /// Frame `index` (a moving camera's, readable) joins the buffer; frames whose indices do not
  /// follow each other make no triplet across the gap.
  void AddFrame(size_t index, const cv::Mat& bgr);
  /// After `frames_done` frames: at a swap frame (a multiple of every_frames) waits for the
  /// update in flight, swaps its weights into the model, and starts the next on the buffer
  /// (unless its swap frame would be the end or after it).
  void AfterFrame(size_t frames_done);
  /// Waits for the update in flight (its weights stay pending until the next swap frame).
  void Wait();

  /// The state as JSON, without waiting for the worker: the weights in use and Adam's state
  /// are named files of the state folder (written by the updates' workers), and an update in
  /// flight is saved as what starts it again. Keeps the files this state and the one saved
  /// before it name, removes older ones.
  std::string SaveState();
  /// Restores what SaveState wrote into this adapter and the model (made with the same state
  /// folder) and starts the update that was in flight again; `load` gives frames again.
  /// Throws IoError naming a bad or missing file, or a state of an earlier format.
  void RestoreState(const std::string& json, const std::function<cv::Mat(size_t)>& load);

  OnlineAdaptStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace devo::train
