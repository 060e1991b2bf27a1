#include "core/synth/camera_path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

namespace devo::synth {
namespace {

// A smooth random signal: a few sinusoids of random period and phase, exactly 0 at t = 0.
class SmoothSignal {
 public:
  SmoothSignal(std::mt19937_64& rng, double min_period, double max_period, int terms = 3) {
    std::uniform_real_distribution<double> period(min_period, max_period), phase(0.0, 2 * M_PI);
    for (int i = 0; i < terms; ++i) {
      terms_.push_back({2 * M_PI / period(rng), phase(rng), 1.0 / (i + 1)});
    }
  }
  double operator()(double t) const {  // in about [-1, 1], 0 at t = 0
    double v = 0.0, norm = 0.0;
    for (const auto& k : terms_) {
      v += k.amplitude * (std::sin(k.omega * t + k.phase) - std::sin(k.phase));
      norm += 2 * k.amplitude;
    }
    return v / norm;
  }

 private:
  struct Term {
    double omega, phase, amplitude;
  };
  std::vector<Term> terms_;
};

// Curvature along the road: a first straight of 40 m, then straights and curves of both
// signs (radius 45-200 m), each 30-140 m long, with curvature ramped over 20 m.
std::vector<double> CurvatureProfile(std::mt19937_64& rng, size_t samples) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> kappa(samples, 0.0);
  size_t i = static_cast<size_t>(40.0 / CameraPath::kStepM);
  while (i < samples) {
    const auto len = static_cast<size_t>((30.0 + 110.0 * u(rng)) / CameraPath::kStepM);
    double k = 0.0;
    if (u(rng) > 0.35) k = (u(rng) < 0.5 ? -1.0 : 1.0) / (45.0 + 155.0 * u(rng));
    for (size_t j = i; j < std::min(samples, i + len); ++j) kappa[j] = k;
    i += len;
  }
  // Box-filter twice over 20 m: continuous curvature, no kinks.
  const int half = static_cast<int>(10.0 / CameraPath::kStepM);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> out(samples, 0.0);
    for (size_t j = 0; j < samples; ++j) {
      double sum = 0.0;
      int n = 0;
      for (int d = -half; d <= half; ++d) {
        const long idx = static_cast<long>(j) + d;
        if (idx < 0 || idx >= static_cast<long>(samples)) continue;
        sum += kappa[static_cast<size_t>(idx)];
        ++n;
      }
      out[j] = sum / n;
    }
    kappa.swap(out);
  }
  for (size_t j = 0; j < std::min(samples, static_cast<size_t>(30.0 / CameraPath::kStepM)); ++j) {
    kappa[j] = 0.0;  // frame 0 on a straight
  }
  return kappa;
}

}  // namespace

Eigen::Vector3d RightOf(double heading_rad) {
  return {std::cos(heading_rad), 0.0, -std::sin(heading_rad)};
}
Eigen::Vector3d Along(double heading_rad) {
  return {std::sin(heading_rad), 0.0, std::cos(heading_rad)};
}

CameraPath::CameraPath(const PathOptions& options) : options_(options) {
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ULL + 11);
  // Speed in m/frame: 0.5-1.5 around 1.0, smooth; optional stops.
  SmoothSignal speed_wave(rng, 60.0, 200.0);
  SmoothSignal lateral(rng, 40.0, 120.0), pitch(rng, 8.0, 30.0), roll(rng, 10.0, 40.0),
      bounce(rng, 5.0, 15.0), yaw_jitter(rng, 15.0, 50.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> speed(static_cast<size_t>(options.frames), 1.0);
  for (size_t t = 0; t < speed.size(); ++t) {
    speed[t] = std::clamp(1.0 + 0.45 * speed_wave(static_cast<double>(t)), 0.5, 1.5);
  }
  if (options.stops) {
    // A stop every ~150 frames: 15 frames braking, 12 standing, 15 accelerating.
    for (size_t start = 60; start + 42 < speed.size();
         start += 120 + static_cast<size_t>(60 * u(rng))) {
      for (size_t k = 0; k < 42; ++k) {
        const double f = k < 15 ? 1.0 - (k + 1) / 15.0 : (k < 27 ? 0.0 : (k - 26) / 15.0);
        speed[start + k] *= f;
      }
    }
  }
  std::vector<double> s_cam(speed.size(), 0.0);
  for (size_t t = 1; t < speed.size(); ++t) s_cam[t] = s_cam[t - 1] + speed[t - 1];

  // Centreline: integrate the curvature; it starts lane_offset to the left of the origin.
  const double length = (s_cam.empty() ? 0.0 : s_cam.back()) + 220.0;
  const auto samples = static_cast<size_t>(length / kStepM) + 2;
  const std::vector<double> kappa = CurvatureProfile(rng, samples);
  centreline_.resize(samples);
  CentrelinePoint p;
  p.x = -options.lane_offset_m;
  for (size_t i = 0; i < samples; ++i) {
    centreline_[i] = p;
    const double mid_heading = p.heading_rad + 0.5 * kappa[i] * kStepM;
    p.x += std::sin(mid_heading) * kStepM;
    p.z += std::cos(mid_heading) * kStepM;
    p.heading_rad += kappa[i] * kStepM;
    p.s_m += kStepM;
  }

  const double deg = M_PI / 180.0;
  for (size_t t = 0; t < speed.size(); ++t) {
    const double tt = static_cast<double>(t);
    const CentrelinePoint c = At(s_cam[t]);
    const double offset = options.lane_offset_m + 0.12 * lateral(tt);
    Eigen::Vector3d position = Eigen::Vector3d(c.x, 0.0, c.z) + offset * RightOf(c.heading_rad);
    position.y() = 0.015 * bounce(tt);
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd(c.heading_rad + 0.4 * deg * yaw_jitter(tt), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.5 * deg * pitch(tt), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.3 * deg * roll(tt), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    poses_.push_back(MakePose(r, position));
  }
}

CentrelinePoint CameraPath::At(double s_m) const {
  const double f = std::clamp(s_m / kStepM, 0.0, static_cast<double>(centreline_.size() - 1));
  const auto i = std::min(static_cast<size_t>(f), centreline_.size() - 2);
  const double a = f - static_cast<double>(i);
  const CentrelinePoint& p = centreline_[i];
  const CentrelinePoint& q = centreline_[i + 1];
  CentrelinePoint out;
  out.x = p.x + a * (q.x - p.x);
  out.z = p.z + a * (q.z - p.z);
  out.heading_rad = p.heading_rad + a * (q.heading_rad - p.heading_rad);
  out.s_m = p.s_m + a * (q.s_m - p.s_m);
  return out;
}

}  // namespace devo::synth
