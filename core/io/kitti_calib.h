// KITTI calibration files.
//  - Odometry `calib.txt`: rows `P0:` .. `P3:` (3x4 rectified projections of cameras 0-3) and
//    `Tr:` (velodyne to camera 0). Rows a task does not need may be absent; asking for an
//    absent row is an IoError that names the file and the row.
//  - Raw `calib_cam_to_cam.txt`: `P_rect_0N:`, `S_rect_0N:` (rectified size) and the rest.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry/pinhole_camera.h"

namespace devo {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

/// The rows of a `KEY: v v v ...` calibration file, with the line each came from.
class CalibFile {
 public:
  /// Parses every `KEY: numbers` line; non-numeric values are allowed only for the keys in
  /// `text_keys` (such as raw KITTI's calib_time). Throws IoError(path, line) otherwise.
  static CalibFile Read(const std::filesystem::path& path,
                        const std::vector<std::string>& text_keys = {});
  /// As Read, from text in memory; `name` is used in messages.
  static CalibFile Parse(std::string_view text, const std::filesystem::path& name,
                         const std::vector<std::string>& text_keys = {});

  const std::filesystem::path& path() const { return path_; }
  bool Has(const std::string& key) const { return rows_.count(key) != 0; }
  /// The values of `key`, which must hold exactly `count` numbers. Throws IoError when the
  /// row is absent ("no P2 row") or has another count (naming its line).
  const std::vector<double>& Values(const std::string& key, size_t count,
                                    const std::string& why = "") const;
  Matrix34d Matrix34(const std::string& key, const std::string& why = "") const;
  /// The line `key` was read from (0 when absent).
  int Line(const std::string& key) const;

 private:
  struct Row {
    int line = 0;
    std::vector<double> values;
  };
  std::filesystem::path path_;
  std::map<std::string, Row> rows_;
};

/// Calibration of a KITTI odometry sequence (`sequences/NN/calib.txt`).
class KittiOdometryCalib {
 public:
  static KittiOdometryCalib Read(const std::filesystem::path& path);
  static KittiOdometryCalib Parse(std::string_view text, const std::filesystem::path& name);

  bool HasProjection(int camera) const;
  /// P<camera>; throws IoError naming the file when the row is absent.
  Matrix34d Projection(int camera) const;
  /// The pinhole model of `camera` for images of width x height.
  PinholeCamera Camera(int camera, int width, int height) const;
  /// Position of camera `camera`'s centre in the rectified camera-0 frame (metres), from
  /// P = K [I | t]: t = K^-1 P(:, 3) and the centre is -t.
  Eigen::Vector3d CentreInCam0(int camera) const;
  bool HasVeloToCam() const { return file_.Has("Tr"); }
  Matrix34d VeloToCam() const { return file_.Matrix34("Tr", "the velodyne-to-camera transform"); }
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  explicit KittiOdometryCalib(CalibFile file) : file_(std::move(file)) {}
  CalibFile file_;
};

/// Rectified calibration of a KITTI raw drive (`<date>/calib_cam_to_cam.txt`).
class KittiRawCamToCam {
 public:
  static KittiRawCamToCam Read(const std::filesystem::path& path);
  static KittiRawCamToCam Parse(std::string_view text, const std::filesystem::path& name);

  /// P_rect_0<camera>.
  Matrix34d RectifiedProjection(int camera) const;
  /// S_rect_0<camera> as (width, height) in pixels.
  Eigen::Vector2i RectifiedSize(int camera) const;
  /// The pinhole model of `camera` for images of width x height (scaled from S_rect when the
  /// image has another size).
  PinholeCamera Camera(int camera, int width, int height) const;
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  explicit KittiRawCamToCam(CalibFile file) : file_(std::move(file)) {}
  CalibFile file_;
};

}  // namespace devo
