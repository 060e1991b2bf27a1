// The odometry pipeline shared by `devo run` and `devo demo`: streams a KITTI-layout
// sequence through core/odometry, saves state for --resume, and writes the outputs.
#pragma once

#include <filesystem>
#include <string>

#include "core/config/run_config.h"

namespace devo::app {

struct RunArgs {
  std::filesystem::path sequence;  ///< sequence folder, or a dataset root with `seq`
  std::string seq;
  std::filesystem::path model, out, gt, config;
  bool resume = false;
  int max_frames = 0;  ///< 0: all
  /// --camera-height: metres, or "auto" (the synthetic sequence's synth.json); empty: the
  /// config's camera_height.height_m.
  std::string camera_height;
  /// A frame that cannot be read: "stop" (state written, exit 2; --resume continues once it is
  /// fixed) or "skip" (its pose interpolated, listed in summary.json).
  std::string on_bad_frame = "stop";
  /// --adapt: "off" or "online" (core/train/online_adapter.h); empty: the config's adapt.mode.
  std::string adapt;
  bool overrides_set = false;
  RunConfig overrides;  ///< used instead of --config when overrides_set (demo)
};

struct RunResult {
  size_t frames = 0;
  double seconds = 0, fps = 0;
  bool evaluated = false;
  double ate_refined_m = 0, ate_raw_m = 0;      ///< sim3-aligned ATE RMSE
  double rpe_t_refined_m = 0, rpe_t_raw_m = 0;  ///< RPE(1) translation RMSE
  double rpe_r_refined_deg = 0, rpe_r_raw_deg = 0;
};

/// Runs the pipeline. Throws InputError on bad input before writing any output where it can
/// (config, model, sequence are checked first).
RunResult RunPipeline(const RunArgs& args);

}  // namespace devo::app
