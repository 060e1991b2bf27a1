#include "core/io/kitti_calib.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "core/common/error.h"
#include "core/common/text_parse.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

void CheckCamera(int camera) {
  if (camera < 0 || camera > 3) {
    throw ConfigError("camera", 0, fmt::format("KITTI camera must be 0-3, got {}", camera));
  }
}

PinholeCamera FromProjection(const Matrix34d& p, int width, int height) {
  PinholeCamera cam;
  cam.fx = p(0, 0);
  cam.fy = p(1, 1);
  cam.cx = p(0, 2);
  cam.cy = p(1, 2);
  cam.width = width;
  cam.height = height;
  return cam;
}

}  // namespace

CalibFile CalibFile::Read(const fs::path& path, const std::vector<std::string>& text_keys) {
  return Parse(ReadTextFile(path), path, text_keys);
}

CalibFile CalibFile::Parse(std::string_view text, const fs::path& path,
                           const std::vector<std::string>& text_keys) {
  CalibFile out;
  out.path_ = path;
  for (const TextLine& line : SplitLines(text)) {
    if (IsBlank(line.text)) continue;
    const size_t colon = line.text.find(':');
    if (colon == std::string::npos || colon == 0) {
      throw IoError(path, line.number, "expected 'KEY: values'");
    }
    std::string key = line.text.substr(0, colon);
    key.erase(0, key.find_first_not_of(" \t"));
    const std::string_view rest = std::string_view(line.text).substr(colon + 1);
    if (std::find(text_keys.begin(), text_keys.end(), key) != text_keys.end()) continue;
    if (out.rows_.count(key) != 0) {
      throw IoError(
          path, line.number,
          fmt::format("row '{}' appears twice (first on line {})", key, out.rows_.at(key).line));
    }
    out.rows_[key] = Row{line.number, ParseNumbers(rest, path, line.number)};
  }
  if (out.rows_.empty()) throw IoError(path, 0, "no calibration rows in file");
  return out;
}

const std::vector<double>& CalibFile::Values(const std::string& key, size_t count,
                                             const std::string& why) const {
  const auto it = rows_.find(key);
  if (it == rows_.end()) {
    throw IoError(path_, 0,
                  fmt::format("no {} row{}", key, why.empty() ? "" : ", needed for " + why));
  }
  if (it->second.values.size() != count) {
    throw IoError(
        path_, it->second.line,
        fmt::format("row {} has {} numbers, expected {}", key, it->second.values.size(), count));
  }
  return it->second.values;
}

int CalibFile::Line(const std::string& key) const {
  const auto it = rows_.find(key);
  return it == rows_.end() ? 0 : it->second.line;
}

Matrix34d CalibFile::Matrix34(const std::string& key, const std::string& why) const {
  const std::vector<double>& v = Values(key, 12, why);
  Matrix34d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<size_t>(r) * 4 + static_cast<size_t>(c)];
  }
  return m;
}

KittiOdometryCalib KittiOdometryCalib::Read(const fs::path& path) {
  return KittiOdometryCalib(CalibFile::Read(path));
}

KittiOdometryCalib KittiOdometryCalib::Parse(std::string_view text, const fs::path& name) {
  return KittiOdometryCalib(CalibFile::Parse(text, name));
}

bool KittiOdometryCalib::HasProjection(int camera) const {
  CheckCamera(camera);
  return file_.Has("P" + std::to_string(camera));
}

Matrix34d KittiOdometryCalib::Projection(int camera) const {
  CheckCamera(camera);
  const std::string key = "P" + std::to_string(camera);
  Matrix34d p = file_.Matrix34(key, fmt::format("camera {}", camera));
  if (!(p(0, 0) > 0.0) || !(p(1, 1) > 0.0) || std::abs(p(2, 2) - 1.0) > 1e-6) {
    throw IoError(
        file_.path(), file_.Line(key),
        fmt::format("P{} is not a rectified projection (fx, fy > 0, P[2][2] = 1)", camera));
  }
  return p;
}

PinholeCamera KittiOdometryCalib::Camera(int camera, int width, int height) const {
  return FromProjection(Projection(camera), width, height);
}

Eigen::Vector3d KittiOdometryCalib::CentreInCam0(int camera) const {
  const Matrix34d p = Projection(camera);
  const Eigen::Vector3d t = p.leftCols<3>().inverse() * p.col(3);
  return -t;
}

KittiRawCamToCam KittiRawCamToCam::Read(const fs::path& path) {
  return KittiRawCamToCam(CalibFile::Read(path, {"calib_time"}));
}

KittiRawCamToCam KittiRawCamToCam::Parse(std::string_view text, const fs::path& name) {
  return KittiRawCamToCam(CalibFile::Parse(text, name, {"calib_time"}));
}

Matrix34d KittiRawCamToCam::RectifiedProjection(int camera) const {
  CheckCamera(camera);
  return file_.Matrix34(fmt::format("P_rect_0{}", camera), fmt::format("camera {}", camera));
}

Eigen::Vector2i KittiRawCamToCam::RectifiedSize(int camera) const {
  CheckCamera(camera);
  const std::string key = fmt::format("S_rect_0{}", camera);
  const auto& v = file_.Values(key, 2, fmt::format("the size of camera {}", camera));
  for (const double x : v) {
    if (!(x >= 1.0 && x <= 1e5) || x != std::floor(x)) {
      throw IoError(file_.path(), file_.Line(key),
                    fmt::format("{} must be two positive whole numbers of pixels", key));
    }
  }
  return Eigen::Vector2i(static_cast<int>(v[0]), static_cast<int>(v[1]));
}

PinholeCamera KittiRawCamToCam::Camera(int camera, int width, int height) const {
  const Eigen::Vector2i size = RectifiedSize(camera);
  const PinholeCamera native = FromProjection(RectifiedProjection(camera), size.x(), size.y());
  if (size.x() == width && size.y() == height) return native;
  return native.Resized(width, height);
}

}  // namespace devo
