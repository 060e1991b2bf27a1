#include "core/io/kitti_raw.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <sstream>

#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/io/image_io.h"
#include "core/io/kitti_calib.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

// A frame number: decimal digits only, within int range (KITTI writes 10 digits, so values up
// to 9999999999 are well formed but beyond int: those are refused, not wrapped).
std::optional<int> ParseFrameNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  int value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace

std::vector<KittiRawFrameRef> ReadSplitFile(const fs::path& path) {
  return ParseSplitText(ReadTextFile(path), path);
}

std::vector<KittiRawFrameRef> ParseSplitText(std::string_view text, const fs::path& path) {
  std::vector<KittiRawFrameRef> refs;
  for (const TextLine& line : SplitLines(text)) {
    if (IsBlank(line.text)) continue;
    std::istringstream in(line.text);
    std::string folder, frame, side, extra;
    in >> folder >> frame >> side;
    if (folder.empty() || frame.empty() || side.empty() || (in >> extra)) {
      throw IoError(path, line.number, "expected '<date>/<drive>_sync <frame> l|r'");
    }
    const std::optional<int> number = ParseFrameNumber(frame);
    if (!number) throw IoError(path, line.number, fmt::format("'{}' is not a frame number", frame));
    if (side != "l" && side != "r") {
      throw IoError(path, line.number, fmt::format("side must be 'l' or 'r', got '{}'", side));
    }
    refs.push_back({folder, *number, side == "l" ? 2 : 3});
  }
  if (refs.empty()) throw IoError(path, 0, "no entries in split file");
  return refs;
}

KittiRawDrive KittiRawDrive::Open(const fs::path& drive_dir, int camera) {
  std::error_code ec;
  if (camera != 2 && camera != 3) {
    throw ConfigError("camera", 0,
                      fmt::format("KITTI raw colour camera must be 2 or 3, got {}", camera));
  }
  if (!fs::is_directory(drive_dir, ec)) throw IoError(drive_dir, 0, "drive folder not found");
  KittiRawDrive drive;
  drive.drive_dir_ = drive_dir;
  drive.camera_index_ = camera;
  const fs::path data = drive_dir / fmt::format("image_0{}", camera) / "data";
  if (!fs::is_directory(data, ec)) throw IoError(data, 0, "image folder not found");
  for (const auto& entry : fs::directory_iterator(data)) {
    if (entry.path().extension() != ".png") continue;
    if (const auto n = ParseFrameNumber(entry.path().stem().string())) drive.frames_.push_back(*n);
  }
  std::sort(drive.frames_.begin(), drive.frames_.end());
  if (drive.frames_.empty()) throw IoError(data, 0, "no .png frames in folder");

  const fs::path calib_path = drive_dir.parent_path() / "calib_cam_to_cam.txt";
  const KittiRawCamToCam calib = KittiRawCamToCam::Read(calib_path);
  const cv::Size size = ReadImageSize(drive.ImagePath(drive.frames_.front()));
  drive.camera_ = calib.Camera(camera, size.width, size.height);
  return drive;
}

fs::path KittiRawDrive::ImagePath(int frame) const {
  return drive_dir_ / fmt::format("image_0{}", camera_index_) / "data" /
         fmt::format("{:010d}.png", frame);
}

std::optional<fs::path> KittiRawDrive::DepthPath(int frame) const {
  const std::string name = fmt::format("{:010d}.png", frame);
  const std::string cam = fmt::format("image_0{}", camera_index_);
  std::error_code ec;
  for (const char* kind : {"velodyne_png16", "groundtruth", "velodyne_raw"}) {
    const fs::path p = drive_dir_ / "proj_depth" / kind / cam / name;
    if (fs::exists(p, ec)) return p;
  }
  return std::nullopt;
}

cv::Mat KittiRawDrive::LoadImage(int frame) const {
  const fs::path path = ImagePath(frame);
  cv::Mat image = ReadColourImage(path);
  if (image.cols != camera_.width || image.rows != camera_.height) {
    throw IoError(path, 0,
                  fmt::format("frame {} is {}x{}, the drive's first frame is {}x{}", frame,
                              image.cols, image.rows, camera_.width, camera_.height));
  }
  return image;
}

cv::Mat KittiRawDrive::LoadDepth(int frame) const {
  const std::optional<fs::path> path = DepthPath(frame);
  if (!path) {
    throw IoError(
        drive_dir_ / "proj_depth", 0,
        fmt::format("no projected depth for frame {} of camera {}", frame, camera_index_));
  }
  cv::Mat depth = ReadDepthPng(*path);
  if (depth.cols != camera_.width || depth.rows != camera_.height) {
    throw IoError(*path, 0,
                  fmt::format("depth is {}x{}, the images are {}x{}", depth.cols, depth.rows,
                              camera_.width, camera_.height));
  }
  return depth;
}

}  // namespace devo
