// Image and depth files. Colour images are 8-bit BGR (OpenCV order); grey files are
// replicated to three channels. Depth maps are float metres, 0 meaning "no measurement";
// on disk they are KITTI depth PNGs (uint16, value = metres x 256, 0 = none).
#pragma once

#include <filesystem>
#include <opencv2/core/mat.hpp>

namespace devo {

/// Reads an image as CV_8UC3 (grey replicated). Throws IoError when missing or undecodable.
cv::Mat ReadColourImage(const std::filesystem::path& path);

/// Reads a KITTI depth PNG into CV_32F metres (0 where there is no measurement).
/// Throws IoError when missing, undecodable or not 16-bit single channel.
cv::Mat ReadDepthPng(const std::filesystem::path& path);

/// Writes CV_32F metres as a KITTI depth PNG (rounded to 1/256 m, clipped to 255.99 m;
/// non-finite and non-positive values become 0), atomically.
void WriteDepthPng(const std::filesystem::path& path, const cv::Mat& depth_m);

/// Writes CV_32FC1 values exactly (a 32-bit float TIFF), atomically: state that must come
/// back bit for bit (a resumed run's keyframe depth).
void WriteFloatTiff(const std::filesystem::path& path, const cv::Mat& values);
/// Reads what WriteFloatTiff wrote. Throws IoError when missing, undecodable or not CV_32FC1.
cv::Mat ReadFloatTiff(const std::filesystem::path& path);

/// Writes any image OpenCV can encode for the extension of `path`, atomically.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image);

/// Width and height of an image file (decodes it once, which also validates it).
/// Throws IoError when missing or undecodable.
cv::Size ReadImageSize(const std::filesystem::path& path);

}  // namespace devo
