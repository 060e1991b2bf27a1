// KITTI raw drives and the Monodepth2/Eigen split files that index them.
//
// Layout: ROOT/<date>/calib_cam_to_cam.txt, ROOT/<date>/<drive>_sync/image_0{2,3}/data/%010d.png
// and projected Velodyne depth in ROOT/<date>/<drive>_sync/proj_depth/velodyne_png16/image_0N/
// (also the KITTI depth benchmark's proj_depth/groundtruth/image_0N/).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"

namespace devo {

/// One entry of a split file: `2011_09_26/2011_09_26_drive_0001_sync 0000000001 l`.
struct KittiRawFrameRef {
  std::string folder;  ///< "<date>/<drive>_sync", relative to the dataset root
  int frame = 0;       ///< frame number within the drive
  int camera = 2;      ///< 2 for "l", 3 for "r"
};

/// Reads a split file. Throws IoError(path, line) on a malformed line.
std::vector<KittiRawFrameRef> ReadSplitFile(const std::filesystem::path& path);
/// As ReadSplitFile, from text in memory; `name` is used in messages.
std::vector<KittiRawFrameRef> ParseSplitText(std::string_view text,
                                             const std::filesystem::path& name);

class KittiRawDrive {
 public:
  /// `drive_dir` is ROOT/<date>/<drive>_sync; the calibration is read from its parent.
  static KittiRawDrive Open(const std::filesystem::path& drive_dir, int camera = 2);

  const std::filesystem::path& drive_dir() const { return drive_dir_; }
  int camera_index() const { return camera_index_; }
  /// Frame numbers present in image_0N/data, ascending.
  const std::vector<int>& frames() const { return frames_; }
  /// The rectified pinhole model, for images of the drive's size.
  const PinholeCamera& camera() const { return camera_; }

  std::filesystem::path ImagePath(int frame) const;
  /// The projected depth PNG of `frame`, when one exists.
  std::optional<std::filesystem::path> DepthPath(int frame) const;
  /// CV_8UC3 BGR. Throws IoError naming the frame when missing or of another size.
  cv::Mat LoadImage(int frame) const;
  /// CV_32F metres, 0 where there is no return. Throws IoError when absent or malformed.
  cv::Mat LoadDepth(int frame) const;

 private:
  KittiRawDrive() = default;
  std::filesystem::path drive_dir_;
  int camera_index_ = 2;
  std::vector<int> frames_;
  PinholeCamera camera_;
};

}  // namespace devo
