// The pinhole camera model of rectified KITTI images: pixel (u, v) of a point p in the camera
// frame (x right, y down, z forward, metres) is (fx x/z + cx, fy y/z + cy); pixel centres sit
// at integer coordinates, as in OpenCV and the KITTI projection matrices.
#pragma once

#include <Eigen/Core>
#include <optional>

namespace devo {

struct PinholeCamera {
  double fx = 0.0, fy = 0.0;  ///< focal lengths (px)
  double cx = 0.0, cy = 0.0;  ///< principal point (px)
  int width = 0, height = 0;  ///< image size (px)

  Eigen::Matrix3d K() const;

  /// Pixel of a camera-frame point; nullopt when the point is not in front of the camera.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_cam) const;

  /// Camera-frame point seen at pixel (u, v) at depth z (metres along the optical axis).
  Eigen::Vector3d Backproject(double u, double v, double depth_m) const;

  /// True when (u, v) lies inside the image, pixel centres from 0 to size-1.
  bool Contains(const Eigen::Vector2d& uv) const;

  /// The same camera for an image resized to new_width x new_height (the image corners stay
  /// the image corners: u' = (u + 0.5) sx - 0.5).
  PinholeCamera Resized(int new_width, int new_height) const;
};

}  // namespace devo
