#include "core/io/kitti_odometry.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/text_parse.h"
#include "core/io/image_io.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

bool LooksLikeSequenceDir(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / "calib.txt", ec) || fs::exists(dir / "times.txt", ec)) return true;
  for (int c = 0; c < 4; ++c) {
    if (fs::is_directory(dir / ("image_" + std::to_string(c)), ec)) return true;
  }
  return false;
}

std::vector<fs::path> ListPngs(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".png")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::vector<double> ReadTimesFile(const fs::path& path) {
  return ParseTimesText(ReadTextFile(path), path);
}

std::vector<double> ParseTimesText(std::string_view text, const fs::path& path) {
  std::vector<double> times;
  for (const TextLine& line : SplitLines(text)) {
    if (IsBlank(line.text)) continue;
    const double t = ParseNumbersExactly(line.text, 1, path, line.number)[0];
    if (!times.empty() && t < times.back()) {
      throw IoError(path, line.number, "times must not decrease");
    }
    times.push_back(t);
  }
  if (times.empty()) throw IoError(path, 0, "no timestamps in file");
  return times;
}

KittiOdometrySequence KittiOdometrySequence::Open(const fs::path& path,
                                                  const std::string& sequence_id,
                                                  const KittiOdometryOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) throw IoError(path, 0, "sequence folder not found");
  if (options.camera < 0 || options.camera > 3) {
    throw ConfigError("--camera", 0,
                      fmt::format("KITTI camera must be 0-3, got {}", options.camera));
  }
  KittiOdometrySequence seq;
  if (!sequence_id.empty() && fs::is_directory(path / "sequences" / sequence_id, ec)) {
    seq.root_ = path;
    seq.id_ = sequence_id;
    seq.sequence_dir_ = path / "sequences" / sequence_id;
  } else if (LooksLikeSequenceDir(path)) {
    seq.sequence_dir_ = fs::weakly_canonical(path);
    seq.id_ = sequence_id.empty() ? seq.sequence_dir_.filename().string() : sequence_id;
    const fs::path parent = seq.sequence_dir_.parent_path();
    if (parent.filename() == "sequences") seq.root_ = parent.parent_path();
  } else if (!sequence_id.empty()) {
    throw IoError(path / "sequences" / sequence_id, 0, "sequence folder not found");
  } else {
    throw IoError(path, 0,
                  "neither a KITTI sequence folder (calib.txt, image_N/) nor a dataset root "
                  "(give the sequence id too)");
  }

  // Images: the requested camera, or the grey camera of the same side.
  int camera = options.camera;
  fs::path image_dir = seq.sequence_dir_ / ("image_" + std::to_string(camera));
  if (!fs::is_directory(image_dir, ec) && camera >= 2 && options.grey_fallback) {
    const fs::path grey_dir = seq.sequence_dir_ / ("image_" + std::to_string(camera - 2));
    if (fs::is_directory(grey_dir, ec)) {
      log::Warn(fmt::format("{} is absent; reading grey {} replicated to three channels",
                            image_dir.string(), grey_dir.string()));
      camera -= 2;
      image_dir = grey_dir;
    }
  }
  if (!fs::is_directory(image_dir, ec)) throw IoError(image_dir, 0, "image folder not found");
  seq.camera_index_ = camera;
  seq.image_paths_ = ListPngs(image_dir);
  if (seq.image_paths_.empty()) throw IoError(image_dir, 0, "no .png images in folder");
  for (size_t i = 0; i < seq.image_paths_.size(); ++i) {
    const std::string expected = fmt::format("{:06d}.png", i);
    if (seq.image_paths_[i].filename() != expected) {
      throw IoError(image_dir / expected, 0,
                    fmt::format("frame {} is missing (found {} instead)", i,
                                seq.image_paths_[i].filename().string()));
    }
  }

  const fs::path times_path = seq.sequence_dir_ / "times.txt";
  if (fs::exists(times_path, ec)) {
    seq.timestamps_s_ = ReadTimesFile(times_path);
    if (seq.timestamps_s_.size() != seq.image_paths_.size()) {
      throw IoError(times_path, 0,
                    fmt::format("{} timestamps but {} images in {}", seq.timestamps_s_.size(),
                                seq.image_paths_.size(), image_dir.string()));
    }
  } else {
    log::Warn(fmt::format("{} is absent; assuming 10 Hz", times_path.string()));
    for (size_t i = 0; i < seq.image_paths_.size(); ++i) seq.timestamps_s_.push_back(0.1 * i);
  }

  seq.calib_ = KittiOdometryCalib::Read(seq.sequence_dir_ / "calib.txt");
  const cv::Size size = ReadImageSize(seq.image_paths_.front());
  seq.camera_ = seq.calib_->Camera(camera, size.width, size.height);
  return seq;
}

const fs::path& KittiOdometrySequence::ImagePath(size_t frame) const {
  DEVO_CHECK(frame < image_paths_.size(), "frame index out of range");
  return image_paths_[frame];
}

cv::Mat KittiOdometrySequence::LoadImage(size_t frame) const {
  const fs::path& path = ImagePath(frame);
  cv::Mat image;
  try {
    image = ReadColourImage(path);
  } catch (const IoError& e) {
    throw IoError(path, 0, fmt::format("frame {}: {}", frame, e.message()));
  }
  if (image.cols != camera_.width || image.rows != camera_.height) {
    throw IoError(path, 0,
                  fmt::format("frame {} is {}x{}, but the sequence's first frame is {}x{}", frame,
                              image.cols, image.rows, camera_.width, camera_.height));
  }
  return image;
}

std::optional<fs::path> KittiOdometrySequence::GroundTruthPath() const {
  if (root_.empty()) return std::nullopt;
  const fs::path gt = root_ / "poses" / (id_ + ".txt");
  std::error_code ec;
  if (!fs::exists(gt, ec)) return std::nullopt;
  return gt;
}

}  // namespace devo
