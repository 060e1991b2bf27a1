// Options of `devo run` (and `devo demo`), read from YAML by the one config loader; every key
// is listed with its meaning in configs/default.yaml.
#pragma once

#include <cstdint>
#include <string>

#include "core/refine/frame_tracker.h"
#include "core/refine/window_refiner.h"

namespace devo {

class ConfigReader;
class ConfigWriter;

/// When a frame becomes a keyframe (core/odometry/keyframe_policy.h): by the flow of the
/// newest keyframe's points under the frame's predicted motion and the exposure change (DSO).
struct KeyframeOptions {
  int max_gap = 8;  ///< a keyframe at least every this many frames
  /// Root-mean-square point flow, translation only, at which that term alone makes a
  /// keyframe, as a share of (width + height) (DSO: 25 px at 640x480).
  double flow_t = 0.0223;
  /// The same for the whole flow, rotation included (DSO: 50 px at 640x480).
  double flow = 0.0446;
  double exposure_log = 0.5;  ///< |log(a_frame / a_keyframe)| at which exposure alone does
  double rmse_ratio = 2.0;    ///< tracking rmse this many times the first: next frame a keyframe
};

struct MapOptions {
  bool enabled = true;
  double resolution_m = 0.25;
  double max_range_m = 30.0;
  double min_depth_m = 1.0;
  int pixel_step = 4;                     ///< every n-th pixel in both directions
  double max_relative_uncertainty = 0.3;  ///< skip pixels with sigma / depth above this ...
  double uncertainty_vs_median = 1.25;    ///< ... and above this x the keyframe's median
  double prob_hit = 0.7, prob_miss = 0.4;
  double clamp_min = 0.12, clamp_max = 0.97;
  double cloud_voxel_m = 0.1;   ///< voxel grid of the exported point cloud
  bool outlier_removal = true;  ///< PCL statistical outlier removal on the cloud
  double min_spacing_m = 2.0;   ///< fuse a keyframe this far from the last fused (or turned)
  double min_turn_deg = 10.0;
};

/// Metric scale from the camera's height above the road (core/odometry/camera_height_scale.h).
struct CameraHeightOptions {
  double height_m = 0;  ///< the camera's height above the road (KITTI 1.65 m); 0: off
  /// The trajectory's scale: 0, the median ratio of all keyframes (one scale, the backend's
  /// shape kept); N, a running median of N keyframes centred on each.
  int window = 0;
  /// Each keyframe's road plane by direct alignment of its road pixels with the next
  /// keyframe's (core/refine/road_alignment.h), in the units of the refined motion between
  /// them; where that fails (and for the last keyframe), the plane of its refined points.
  /// false: the refined points' plane always.
  bool road_alignment = false;
};

/// `devo run --adapt online` (core/train/online_adapter.h): a worker fine-tunes a copy of the
/// networks on the sequence's recent frames with the training objective while the run goes;
/// the tracker swaps the new weights in at fixed frames, so a run stays deterministic.
struct OnlineAdaptOptions {
  std::string mode = "off";  ///< off or online
  /// An update starts after every this many frames, on the frames seen so far; its weights are
  /// swapped in when the next one starts (the tracker waits there if it is not done). 40 keeps
  /// 83-86 % of the frame rate on 2 cores (docs/results.md).
  int every_frames = 40;
  int steps = 1;       ///< optimiser steps an update
  int batch_size = 2;  ///< triplets a step (the newest and random ones of the buffer)
  int scales = 4;      ///< scales of the objective (training's loss.scales; 1 is cheaper)
  /// photometric (L_p with both masks but M_o, smoothness, L_r: no source depth is rendered,
  /// half the cost) or full (the training objective, with L_d and M_o).
  std::string objective = "photometric";
  int buffer_frames = 100;  ///< recent frames kept for the triplets (a replay buffer)
  double lr = 1e-4;         ///< Adam, constant
  /// decoders (depth and pose decoders; the encoders stay, ORB-SfMLearner's choice) or all.
  std::string parts = "decoders";
  int threads = 1;  ///< the worker's LibTorch threads
  /// The worker thread's nice value (0..19): above the tracker's 0 it takes the CPU the
  /// tracker leaves, most of it when the tracker waits.
  int nice = 10;
  uint64_t seed = 7;  ///< the updates' sampling, augmentation and planes
};

struct RunConfig {
  /// LibTorch threads; 0: one while the refinement overlaps the network (each gets a core of
  /// two), else two. See InferenceThreads.
  int threads = 0;
  int work_width = 640;  ///< images are processed at most this wide (aspect kept)
  /// A frame whose grey levels (work size) vary less than this standard deviation is blank
  /// (a black or washed-out frame, a lens cap): it is skipped as an unreadable one is, its
  /// pose interpolated; 0: off.
  double min_frame_contrast = 2.0;
  /// A frame differing from the one before by less than this mean absolute difference (both
  /// at a quarter of the work size, normalised to zero mean and unit deviation, so exposure
  /// changes do not count) shows a camera standing still: it keeps the pose of the frame
  /// before and is not given to the networks; 0: off.
  double static_frame_difference = 0.07;
  KeyframeOptions keyframe;
  int window = 6;      ///< keyframes in the sliding window
  bool refine = true;  ///< false: the raw pose-network chain
  /// Refine the window on a worker thread while the next frame goes through DevNet (the same
  /// results as one after the other; it uses the core the one-thread solver leaves idle).
  bool overlap = true;
  RefineOptions refine_options;
  TrackOptions tracking;      ///< every frame tracked against the newest keyframe (with refine)
  bool oracle_depth = false;  ///< ground-truth depth (synthetic depth_2/) instead of the network's
  /// Metres per network unit of DevNet's depth, uncertainty and translation: 0 takes the
  /// model's own (meta.json metres_per_unit, `devo calibrate`); a positive value overrides it
  /// (stated in the run's output). The metre-valued keys (refine, map) assume metres.
  double network_scale = 0.0;
  CameraHeightOptions camera_height;
  int checkpoint_every = 50;  ///< frames between saved states (for --resume)
  MapOptions map;
  OnlineAdaptOptions adapt;
};

/// The LibTorch thread count a run uses (resolves `threads: 0`).
int InferenceThreads(const RunConfig& config);

/// Reads every key (then Finish(): unknown keys are errors naming file and line).
RunConfig ReadRunConfig(ConfigReader& reader);
void WriteRunConfig(const RunConfig& config, ConfigWriter* writer);

}  // namespace devo
