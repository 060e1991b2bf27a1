// Training samples of self-supervised DevNet: a target frame with its neighbours at -step and
// +step (the paper's frames (0, -1, +1)), from KITTI odometry sequences (also what `devo
// synth` writes) or from KITTI raw drives indexed by a Monodepth2/Eigen split file.
// Torch-free: frames are decoded lazily as OpenCV images with their camera.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/config/train_config.h"
#include "core/geometry/pinhole_camera.h"

namespace devo::train {

struct Triplet {
  std::array<cv::Mat, 3> bgr;  ///< target, previous, next (CV_8UC3, one size)
  PinholeCamera camera;        ///< intrinsics of these images
  std::string id;              ///< "seq 00 frame 12" style, for messages
  bool replay = false;         ///< from the replay set of a MixTriplets dataset
};

class TripletDataset {
 public:
  virtual ~TripletDataset() = default;
  virtual size_t size() const = 0;
  /// Decodes sample `index`; throws IoError naming the frame on a bad file.
  virtual Triplet Load(size_t index) const = 0;
  /// Sample `index` of training epoch `epoch` (the batch loader's call): the same as Load but
  /// for a dataset whose samples change from epoch to epoch (MixTriplets' replay).
  virtual Triplet LoadInEpoch(size_t index, int64_t epoch) const {
    (void)epoch;
    return Load(index);
  }
  /// Short description ("odometry: 3 sequences, 597 triplets").
  virtual std::string Describe() const = 0;
};

/// Every frame with both neighbours present in the given sequences of a KITTI odometry root
/// (all sequences under ROOT/sequences when the list is empty), or of one sequence folder
/// (calib.txt, image_N/) given as the root with no sequences listed. Throws IoError when a
/// sequence is missing or malformed, ConfigError when no triplet is left.
std::unique_ptr<TripletDataset> OpenOdometryTriplets(const TrainDataOptions& options);

/// The split file's frames whose neighbours exist in their drive (ROOT/<date>/<drive>_sync).
std::unique_ptr<TripletDataset> OpenKittiRawTriplets(const TrainDataOptions& options);

/// Every frame of one KITTI raw drive folder (`options.root`, camera `options.camera`) whose
/// neighbours exist.
std::unique_ptr<TripletDataset> OpenKittiRawDriveTriplets(const TrainDataOptions& options);

/// One of the above, as `options.kind` says (the replay keys are not read here).
std::unique_ptr<TripletDataset> OpenTriplets(const TrainDataOptions& options);

/// `target` followed by m = round(n f / (1 - f)) replay samples (at least one), so that a share
/// `replay_fraction` = f of a shuffled epoch is replay. The replay rotates: epoch e replays
/// samples e m ... e m + m - 1 (modulo its size) of a fixed shuffle of `replay`, so every
/// replay sample is used, equally often, however small the target is (Load: epoch 0). Both
/// must outlive the result.
std::unique_ptr<TripletDataset> MixTriplets(const TripletDataset& target,
                                            const TripletDataset& replay, double replay_fraction);

}  // namespace devo::train
