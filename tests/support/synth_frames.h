// Small exact synthetic frames for the backend's tests (and bench/refine_bench): a 640x192
// street without moving objects, its images as the float grey the backend reads, and poses
// perturbed at random.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>

#include <opencv2/imgproc.hpp>

#include "core/geometry/se3.h"
#include "core/synth/synthetic_sequence.h"

namespace devo::testing {

inline SynthOptions StaticStreet(uint64_t seed, size_t frames) {
  SynthOptions o;
  o.frames = frames;
  o.seed = seed;
  o.width = 640;
  o.height = 192;
  o.supersample = 2;
  o.moving_objects = 0;
  return o;
}

/// CV_32FC1 grey levels 0..255 of a CV_8UC3 BGR image.
inline cv::Mat GreyF(const cv::Mat& bgr) {
  cv::Mat g, f;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  g.convertTo(f, CV_32F);
  return f;
}

/// p turned by `degrees` about a random axis and moved by `metres` in a random direction, both
/// in its own axes (the axis drawn first, then the direction, from N(0, 1) draws of `rng`).
inline Pose Perturbed(const Pose& p, double metres, double degrees, std::mt19937_64* rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(n01(*rng), n01(*rng), n01(*rng)).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(n01(*rng), n01(*rng), n01(*rng)).normalized();
  Pose delta = Pose::Identity();
  delta.topLeftCorner<3, 3>() = Eigen::AngleAxisd(degrees * M_PI / 180.0, axis).toRotationMatrix();
  delta.topRightCorner<3, 1>() = metres * dir;
  return p * delta;
}

}  // namespace devo::testing
