// Small exact synthetic frames for the backend's tests: a 640x192 street without moving
// objects, and its images as the float grey the backend reads.
#pragma once

#include <cstdint>

#include <opencv2/imgproc.hpp>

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

}  // namespace devo::testing
