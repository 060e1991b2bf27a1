// DevNet inference for the rest of devo, without LibTorch in the interface: depth (and its
// uncertainty) of one image, and relative motion and brightness of an image pair. Images of
// any size are resized to the model's resolution with the intrinsics scaled alike; depth is
// returned at the input size, in metres where the model knows its scale (meta.json's
// metres_per_unit multiplies depth, uncertainty and translation).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"
#include "core/net/model_spec.h"

namespace devo {
namespace net {
struct InferenceNetwork;  // core/net/inference_network.h (LibTorch)
}

struct DepthPrediction {
  cv::Mat depth_m;        ///< CV_32FC1 at the input size
  cv::Mat uncertainty_m;  ///< CV_32FC1, standard deviation of depth under the plane weights
};

struct MotionPrediction {
  Pose second_from_first;   ///< maps points of the first image's camera into the second's
  double a = 1.0, b = 0.0;  ///< brightness: a * (second warped into first) + b ~ first
};

struct InferenceOptions {
  int threads = 2;  ///< intra-op threads of LibTorch
  /// NHWC layout for the convolutions (measured: pose net 38 -> 30 ms, depth unchanged, at
  /// 192x640 on 2 threads; bench/run_net_bench.sh).
  bool channels_last = true;
};

class DepthPoseModel {
 public:
  /// Loads a model folder (meta.json + model.pt). Throws IoError/ConfigError naming the file.
  static DepthPoseModel Load(const std::filesystem::path& dir,
                             const InferenceOptions& options = {});
  /// Writes a freshly initialised (untrained, seeded) model folder.
  static void CreateUntrained(const std::filesystem::path& dir, const ModelSpec& spec,
                              uint64_t seed);

  struct ImportSummary {
    int copied = 0, partial = 0;
    std::vector<std::string> skipped;
  };
  /// Builds a model of `spec` (seeded), imports the Monodepth2-style weights converted by
  /// tools/convert_pth.py from `converted_dir` (see core/net/weight_import.h for the key
  /// mapping; `spec.decoder` "released" takes DevNet's released decoder, whose density
  /// channel 0 is the far plane unless `released_near_to_far`) and writes the model folder
  /// `out_dir`.
  static ImportSummary ImportMonodepth2(const std::filesystem::path& converted_dir,
                                        const std::filesystem::path& out_dir, const ModelSpec& spec,
                                        uint64_t seed, bool released_near_to_far = false);

  DepthPoseModel(DepthPoseModel&&) noexcept;
  DepthPoseModel& operator=(DepthPoseModel&&) noexcept;
  ~DepthPoseModel();

  const ModelSpec& spec() const;
  /// Metres per network unit that PredictDepth and PredictMotion apply: meta.json's
  /// metres_per_unit, or 1 (network units, with a warning at Load) where the folder has none.
  double metres_per_unit() const;
  /// Replaces it (a run config's network_scale).
  void OverrideMetresPerUnit(double metres_per_unit);
  /// Records a model's scale in its meta.json (`devo calibrate`); model.pt is untouched.
  static void WriteScale(const std::filesystem::path& dir, double metres_per_unit,
                         const std::string& source);
  /// Intrinsics the model assumes for an image of width x height without calibration.
  PinholeCamera DefaultCamera(int width, int height) const;

  /// Puts `network` (net::MakeInferenceNetwork of a model of this spec) in place of the
  /// networks in use, from the next prediction on, and returns the one it replaced: online
  /// adaptation swaps its weights in so.
  std::unique_ptr<net::InferenceNetwork> ReplaceNetwork(
      std::unique_ptr<net::InferenceNetwork> network);
  const InferenceOptions& options() const;

  /// `bgr` CV_8UC3 of any size; `camera` its intrinsics.
  DepthPrediction PredictDepth(const cv::Mat& bgr, const PinholeCamera& camera) const;
  MotionPrediction PredictMotion(const cv::Mat& first_bgr, const cv::Mat& second_bgr) const;

 private:
  DepthPoseModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace devo
