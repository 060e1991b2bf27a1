// Synthetic KITTI-format driving sequences with exact ground truth: `devo synth`.
//
// A seeded procedural street (core/synth/street_world.h) seen from a car-like camera path
// (core/synth/camera_path.h), ray cast exactly with supersampling. Each frame has its image
// (after a per-frame exposure change I' = a I + b and optional sensor noise), the exact depth
// along each pixel-centre ray (metres; 0 = sky), and a mask of pixels on moving objects.
// Usable in memory (tests) or written in the KITTI odometry layout.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/trajectory.h"

namespace devo {

struct SynthOptions {
  int frames = 200;
  uint64_t seed = 1;
  int width = 1242, height = 375;  ///< KITTI raw 2011_09_26 geometry by default
  int supersample = 3;             ///< k x k samples a pixel (anti-aliasing)
  double noise_sigma = 0.0;        ///< sensor noise, standard deviation in [0, 1] intensity
  bool brightness_changes = true;  ///< per-frame gain and bias, as exposure changes
  bool stops = false;              ///< the car stops now and then
  int moving_objects = 3;          ///< cars driving on the road
  std::string sequence = "00";     ///< sequence id in the KITTI layout
  /// Injected faults, "black@40,freeze@60-64,..." (core/synth/frame_faults.h); "" for none.
  std::string faults;
  /// The appearance (core/synth/look.h): light, palette, camera height and focal length.
  std::string look = "default";
};

/// "kitti" (1242x375) or "small" (640x192, the usual network resolution). Throws ConfigError.
SynthOptions SynthPreset(const std::string& name);

struct SynthFrame {
  cv::Mat image;    ///< CV_8UC3 BGR
  cv::Mat depth_m;  ///< CV_32FC1, exact z of the pixel-centre ray's hit, 0 for sky
  cv::Mat moving;   ///< CV_8UC1, 255 where the pixel centre sees a moving object
  Pose world_from_cam;
  double gain = 1.0, bias = 0.0;  ///< image = clamp(gain * radiance + bias) before noise
  double timestamp_s = 0.0;
};

/// Exact depth along the ray through one (sub)pixel.
struct SynthRay {
  double depth_m = 0.0;  ///< 0 for sky
  bool moving = false;
};

class SyntheticSequence {
 public:
  /// Builds the world and the path; throws ConfigError on invalid options.
  explicit SyntheticSequence(const SynthOptions& options);
  ~SyntheticSequence();
  SyntheticSequence(SyntheticSequence&&) noexcept;
  SyntheticSequence& operator=(SyntheticSequence&&) noexcept;

  const SynthOptions& options() const;
  size_t size() const;
  const PinholeCamera& camera() const;
  const Pose& WorldFromCam(size_t frame) const;
  double Gain(size_t frame) const;
  double Bias(size_t frame) const;
  /// Poses of every frame with 10 Hz timestamps (the ground truth).
  Trajectory GroundTruth() const;

  /// Renders frame `frame` (deterministic: the same options give the same bytes).
  SynthFrame Render(size_t frame) const;
  /// Casts the single ray through pixel coordinates (u, v) of frame `frame`.
  SynthRay Cast(size_t frame, double u, double v) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the sequence under `root` in the KITTI odometry layout:
/// sequences/NN/{image_2, image_0, depth_2, moving_2}/%06d.png, calib.txt (P0..P3, Tr),
/// times.txt, brightness.txt ("gain bias" a line), synth.json (options), and poses/NN.txt.
/// Frames with a `corrupt` fault have their image_2 and image_0 files cut to a third.
/// Every file goes through a temporary file and a rename; progress is shown.
void WriteKittiSequence(const SyntheticSequence& sequence, const std::filesystem::path& root);

/// The options a written sequence was made with, read from its `synth.json` (so that the same
/// world can be built again, for example to cast exact rays). Throws IoError naming the file.
SynthOptions ReadSynthOptions(const std::filesystem::path& synth_json);

}  // namespace devo
