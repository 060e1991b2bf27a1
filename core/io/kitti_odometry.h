// A KITTI odometry sequence, read lazily: opening it reads calib.txt and times.txt and lists
// the image files; frames are decoded one at a time on request.
//
// Layout (the official one): ROOT/sequences/NN/{calib.txt, times.txt, image_0..image_3/%06d.png}
// and ROOT/poses/NN.txt (ground truth, world_from_cam of camera 0, frame 0 at the origin).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/trajectory.h"
#include "core/io/kitti_calib.h"

namespace devo {

struct KittiOdometryOptions {
  /// Camera whose images are read: 2 (left colour, the default), 3, 0 or 1 (grey).
  int camera = 2;
  /// When the colour folder of camera 2/3 is absent, read grey camera 0/1 instead (replicated
  /// to three channels) with a warning, rather than failing.
  bool grey_fallback = true;
};

class KittiOdometrySequence {
 public:
  /// `path` is either a dataset root (then `sequence_id`, e.g. "09", is required) or a
  /// sequence folder (then `sequence_id` may be empty; it is taken from the folder name).
  /// Throws IoError when a needed file is missing or malformed.
  static KittiOdometrySequence Open(const std::filesystem::path& path,
                                    const std::string& sequence_id = "",
                                    const KittiOdometryOptions& options = {});

  const std::string& id() const { return id_; }
  const std::filesystem::path& sequence_dir() const { return sequence_dir_; }
  size_t size() const { return image_paths_.size(); }
  /// The camera whose images are read (may differ from the one asked for after a fallback).
  int camera_index() const { return camera_index_; }
  bool grey() const { return camera_index_ < 2; }
  const PinholeCamera& camera() const { return camera_; }
  const KittiOdometryCalib& calib() const { return *calib_; }
  /// Seconds from times.txt, one per frame.
  const std::vector<double>& timestamps_s() const { return timestamps_s_; }

  const std::filesystem::path& ImagePath(size_t frame) const;
  /// Decodes frame `frame` as CV_8UC3 BGR. Throws IoError naming the frame when it is
  /// missing, corrupt, or of another size than the sequence's first frame.
  cv::Mat LoadImage(size_t frame) const;

  /// ROOT/poses/NN.txt when it exists.
  std::optional<std::filesystem::path> GroundTruthPath() const;

 private:
  KittiOdometrySequence() = default;
  std::string id_;
  std::filesystem::path sequence_dir_;
  std::filesystem::path root_;
  int camera_index_ = 2;
  std::optional<KittiOdometryCalib> calib_;  // always set by Open()
  PinholeCamera camera_;
  std::vector<double> timestamps_s_;
  std::vector<std::filesystem::path> image_paths_;
};

/// Reads times.txt (one number a line, seconds). Throws IoError(path, line) on bad lines.
std::vector<double> ReadTimesFile(const std::filesystem::path& path);
/// As ReadTimesFile, from text in memory; `name` is used in messages.
std::vector<double> ParseTimesText(std::string_view text, const std::filesystem::path& name);

}  // namespace devo
