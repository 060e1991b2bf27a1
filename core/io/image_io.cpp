#include "core/io/image_io.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/atomic_file.h"
#include "core/common/error.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

cv::Mat Decode(const fs::path& path, int flags) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, 0, "image not found");
  cv::Mat image = cv::imread(path.string(), flags);
  if (image.empty()) throw IoError(path, 0, "cannot decode image (corrupt or unsupported)");
  return image;
}

}  // namespace

cv::Mat ReadColourImage(const fs::path& path) {
  cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  if (image.depth() != CV_8U) throw IoError(path, 0, "expected an 8-bit image");
  switch (image.channels()) {
    case 1:
      cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
      break;
    case 3:
      break;
    case 4:
      cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
      break;
    default:
      throw IoError(path, 0, "expected 1, 3 or 4 channels");
  }
  return image;
}

cv::Mat ReadDepthPng(const fs::path& path) {
  const cv::Mat raw = Decode(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (raw.type() != CV_16UC1) {
    throw IoError(path, 0, "expected a 16-bit single-channel KITTI depth PNG");
  }
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, 1.0 / 256.0);
  return depth;
}

void WriteFloatTiff(const fs::path& path, const cv::Mat& values) {
  DEVO_CHECK(values.type() == CV_32FC1, "WriteFloatTiff needs CV_32FC1 values");
  WriteImage(path, values);
}

cv::Mat ReadFloatTiff(const fs::path& path) {
  cv::Mat values = Decode(path, cv::IMREAD_UNCHANGED);
  if (values.type() != CV_32FC1) {
    throw IoError(path, 0, "expected a single-channel 32-bit float TIFF");
  }
  return values;
}

void WriteDepthPng(const fs::path& path, const cv::Mat& depth_m) {
  DEVO_CHECK(depth_m.type() == CV_32FC1, "depth must be CV_32FC1 metres");
  cv::Mat raw(depth_m.size(), CV_16UC1);
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* in = depth_m.ptr<float>(r);
    uint16_t* out = raw.ptr<uint16_t>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      const float d = in[c];
      out[c] = (std::isfinite(d) && d > 0.0f)
                   ? static_cast<uint16_t>(std::min(65535.0f, std::round(d * 256.0f)))
                   : uint16_t{0};
    }
  }
  WriteImage(path, raw);
}

void WriteImage(const fs::path& path, const cv::Mat& image) {
  WriteThroughTemporary(path, [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string(), image)) throw IoError(path, 0, "cannot encode image");
  });
}

cv::Size ReadImageSize(const fs::path& path) {
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  return image.size();
}

}  // namespace devo
