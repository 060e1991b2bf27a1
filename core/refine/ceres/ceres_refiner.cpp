// The Ceres implementation of WindowRefiner (see core/refine/window_refiner.h for the model).
// Poses are (Eigen quaternion, translation) blocks on EigenQuaternionManifold x R^3, exposures
// (log a, b), inverse depths one scalar per point. Images and depth maps are interpolated with
// Ceres' own BiCubicInterpolator; derivatives by automatic differentiation.
#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <tuple>
#include <utility>

#include "core/common/error.h"
#include "core/refine/window_refiner.h"

namespace devo {
namespace {

using Grid = ceres::Grid2D<float, 1>;
using Interpolator = ceres::BiCubicInterpolator<Grid>;

// DSO's 8-pixel pattern around a point.
constexpr std::array<std::array<int, 2>, 8> kPattern{
    {{0, -2}, {-1, -1}, {1, -1}, {-2, 0}, {0, 0}, {2, 0}, {-1, 1}, {0, 2}}};

struct Intrinsics {
  double fx, fy, cx, cy;
};

// Points of host h moved into target t: X_t = R_t^T (R_h X_h + t_h - t_t).
template <typename T>
Eigen::Matrix<T, 3, 1> HostToTarget(const T* qh, const T* th, const T* qt, const T* tt,
                                    const Eigen::Matrix<T, 3, 1>& x_host) {
  const Eigen::Map<const Eigen::Quaternion<T>> q_h(qh), q_t(qt);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_h(th), t_t(tt);
  return q_t.conjugate() * (q_h * x_host + t_h - t_t);
}

struct PhotometricCost {
  PhotometricCost(const Interpolator* target, const Intrinsics& k, double u, double v,
                  const std::array<double, 8>& host_values)
      : target_(target), k_(k), u_(u), v_(v), host_(host_values) {}

  template <typename T>
  bool operator()(const T* qh, const T* th, const T* qt, const T* tt, const T* ab_h, const T* ab_t,
                  const T* rho, const T* scale_h, T* residual) const {
    const T ratio = ceres::exp(ab_t[0] - ab_h[0]);
    const T depth_factor = ceres::exp(scale_h[0]) / rho[0];
    for (size_t i = 0; i < kPattern.size(); ++i) {
      const double u = u_ + kPattern[i][0], v = v_ + kPattern[i][1];
      const Eigen::Matrix<T, 3, 1> ray(T((u - k_.cx) / k_.fx), T((v - k_.cy) / k_.fy), T(1.0));
      const Eigen::Matrix<T, 3, 1> x =
          HostToTarget(qh, th, qt, tt, Eigen::Matrix<T, 3, 1>(ray * depth_factor));
      const T z = x.z() < T(1e-3) ? T(1e-3) : x.z();
      const T pu = T(k_.fx) * x.x() / z + T(k_.cx);
      const T pv = T(k_.fy) * x.y() / z + T(k_.cy);
      T value;
      target_->Evaluate(pv, pu, &value);
      residual[i] = value - ratio * (T(host_[i]) - ab_h[1]) - ab_t[1];
    }
    return true;
  }

 private:
  const Interpolator* target_;
  Intrinsics k_;
  double u_, v_;
  std::array<double, 8> host_;
};

// Interpolated depths below this (metres, before the depth scale) count as "no depth".
constexpr double kMinDepthM = 0.05;

struct DepthConsistencyCost {
  DepthConsistencyCost(const Interpolator* target_depth, const Intrinsics& k, double u, double v,
                       double weight)
      : depth_(target_depth), k_(k), u_(u), v_(v), w_(weight) {}

  template <typename T>
  bool operator()(const T* qh, const T* th, const T* qt, const T* tt, const T* rho,
                  const T* scale_h, const T* scale_t, T* residual) const {
    const Eigen::Matrix<T, 3, 1> ray(T((u_ - k_.cx) / k_.fx), T((v_ - k_.cy) / k_.fy), T(1.0));
    const Eigen::Matrix<T, 3, 1> x = HostToTarget(
        qh, th, qt, tt, Eigen::Matrix<T, 3, 1>(ray * (ceres::exp(scale_h[0]) / rho[0])));
    const T z = x.z() < T(1e-3) ? T(1e-3) : x.z();
    const T pu = T(k_.fx) * x.x() / z + T(k_.cx);
    const T pv = T(k_.fy) * x.y() / z + T(k_.cy);
    T d;
    depth_->Evaluate(pv, pu, &d);
    // Where the point moved next to a pixel without depth (0: sky, or none), the bicubic
    // interpolation swings towards 0 or below and the relative difference has no meaning (its
    // denominator can reach 0): no constraint there.
    if (d < T(kMinDepthM)) {
      residual[0] = T(0.0);
      return true;
    }
    d *= ceres::exp(scale_t[0]);
    residual[0] = T(w_) * (z - d) / (z + d);
    return true;
  }

 private:
  const Interpolator* depth_;
  Intrinsics k_;
  double u_, v_, w_;
};

// w (x - x0) on one scalar: the inverse-depth prior and the depth-scale prior.
struct ScalarPrior {
  ScalarPrior(double x0, double weight) : x0_(x0), w_(weight) {}
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = T(w_) * (x[0] - T(x0_));
    return true;
  }

 private:
  double x0_, w_;
};

// Prior towards the measured prev_from_this: r = [2 vec(q_e) / sigma_r, t_e / sigma_t] with
// T_e = T_meas^-1 (T_prev^-1 T_this).
struct RelativePosePrior {
  RelativePosePrior(const Pose& prev_from_this, double sigma_rot_rad, double sigma_t_m)
      : q_meas_(Eigen::Matrix3d(prev_from_this.topLeftCorner<3, 3>())),
        t_meas_(prev_from_this.topRightCorner<3, 1>()),
        sr_(sigma_rot_rad),
        st_(sigma_t_m) {
    q_meas_.normalize();
  }
  template <typename T>
  bool operator()(const T* qp, const T* tp, const T* qc, const T* tc, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_p(qp), q_c(qc);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_p(tp), t_c(tc);
    const Eigen::Quaternion<T> q_rel = q_p.conjugate() * q_c;
    const Eigen::Matrix<T, 3, 1> t_rel = q_p.conjugate() * (t_c - t_p);
    const Eigen::Quaternion<T> q_m = q_meas_.cast<T>();
    const Eigen::Quaternion<T> q_e = q_m.conjugate() * q_rel;
    const Eigen::Matrix<T, 3, 1> t_e = q_m.conjugate() * (t_rel - t_meas_.cast<T>());
    const T sign = q_e.w() < T(0) ? T(-1) : T(1);
    residual[0] = sign * T(2.0 / sr_) * q_e.x();
    residual[1] = sign * T(2.0 / sr_) * q_e.y();
    residual[2] = sign * T(2.0 / sr_) * q_e.z();
    residual[3] = t_e.x() / T(st_);
    residual[4] = t_e.y() / T(st_);
    residual[5] = t_e.z() / T(st_);
    return true;
  }

 private:
  Eigen::Quaterniond q_meas_;
  Eigen::Vector3d t_meas_;
  double sr_, st_;
};

// Huber on the photometric residuals in grey levels, divided by the variance sigma^2 of the
// window's photometric noise (set once the residuals at the initial poses are known), so
// that they weigh against the priors, which are in units of their own sigmas.
class NormalisedHuber final : public ceres::LossFunction {
 public:
  explicit NormalisedHuber(double delta) : huber_(delta) {}
  void set_sigma(double sigma) { inv_var_ = 1.0 / (sigma * sigma); }
  void Evaluate(double s, double rho[3]) const override {
    huber_.Evaluate(s, rho);
    for (int i = 0; i < 3; ++i) rho[i] *= inv_var_;
  }

 private:
  ceres::HuberLoss huber_;
  double inv_var_ = 1.0;
};

struct FrameBlocks {
  std::array<double, 4> q{};  // x, y, z, w (Eigen storage)
  std::array<double, 3> t{};
  std::array<double, 2> ab{};  // log a, b
  double log_scale = 0;        // s of the depth map
};

struct Point {
  size_t host;
  double u, v;
  double rho;
  std::array<double, 8> values;
};

class CeresRefiner final : public WindowRefiner {
 public:
  explicit CeresRefiner(const RefineOptions& options) : o_(options) {}

  RefineSummary Refine(RefineProblem* problem) override {
    const auto start = std::chrono::steady_clock::now();
    RefineSummary summary;
    auto& frames = problem->frames;
    const size_t n = frames.size();
    if (n < 2) {
      summary.message = "fewer than two keyframes";
      return summary;
    }
    for (const auto& f : frames) {
      DEVO_CHECK(f.grey.type() == CV_32FC1, "grey must be CV_32F");
      DEVO_CHECK(f.depth_m.type() == CV_32FC1 && f.depth_m.size() == f.grey.size(),
                 "depth must be CV_32F of the image size");
    }
    std::vector<FrameBlocks> blocks(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Quaterniond q(Eigen::Matrix3d(frames[i].world_from_cam.topLeftCorner<3, 3>()));
      const Eigen::Quaterniond qn = q.normalized();
      blocks[i].q = {qn.x(), qn.y(), qn.z(), qn.w()};
      const Eigen::Vector3d t = frames[i].world_from_cam.topRightCorner<3, 1>();
      blocks[i].t = {t.x(), t.y(), t.z()};
      blocks[i].ab = {std::log(std::max(frames[i].a, 1e-6)), frames[i].b};
      blocks[i].log_scale = frames[i].log_depth_scale;
    }
    // Coarse to fine: each level halves the images (area) and the intrinsics.
    const int coarsest = std::max(o_.pyramid_levels, 1) - 1;
    // The coarsest level serves the rotation search and then the first solve.
    RefineProblem scaled = coarsest > 0 ? Downscaled(*problem, coarsest) : RefineProblem();
    if (o_.init_search_deg > 0) {
      std::tie(summary.init_yaw_deg, summary.init_pitch_deg) =
          SearchNewestRotation(coarsest > 0 ? scaled : *problem, coarsest, &blocks);
    }
    bool ok = true;
    for (int level = coarsest; level >= 0 && ok; --level) {
      const RefineProblem* current = problem;
      if (level > 0) {
        if (level < coarsest) scaled = Downscaled(*problem, level);
        current = &scaled;
      }
      RefineSummary level_summary;
      ok = SolveLevel(*current, &blocks, &level_summary);
      if (summary.iterations == 0) summary.initial_cost = level_summary.initial_cost;
      if (level == 0 || !ok) {
        summary.initial_cost = level_summary.initial_cost;  // the finest level's, comparable
        summary.final_cost = level_summary.final_cost;
        summary.points = level_summary.points;
        summary.photometric_residuals = level_summary.photometric_residuals;
        summary.depth_residuals = level_summary.depth_residuals;
        summary.message = level_summary.message;
      }
      summary.iterations += level_summary.iterations;
      ok = ok && level_summary.usable;
    }
    summary.usable = ok;
    if (summary.usable) {
      for (size_t i = 1; i < n; ++i) {
        const Eigen::Quaterniond q(blocks[i].q[3], blocks[i].q[0], blocks[i].q[1], blocks[i].q[2]);
        Pose p = Pose::Identity();
        p.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
        p.topRightCorner<3, 1>() = Eigen::Vector3d(blocks[i].t[0], blocks[i].t[1], blocks[i].t[2]);
        frames[i].world_from_cam = p;
        frames[i].a = std::exp(blocks[i].ab[0]);
        frames[i].b = blocks[i].ab[1];
        frames[i].log_depth_scale = blocks[i].log_scale;
      }
    }
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
  }

 private:
  // The problem at pyramid level `level` (> 0): images area-averaged, depth maps sampled,
  // intrinsics scaled by 2^-level.
  static RefineProblem Downscaled(const RefineProblem& problem, int level) {
    RefineProblem scaled;
    const double f = 1.0 / static_cast<double>(1 << level);
    const int w = static_cast<int>(std::lround(problem.camera.width * f));
    const int h = static_cast<int>(std::lround(problem.camera.height * f));
    scaled.camera = problem.camera.Resized(w, h);
    for (const auto& fr : problem.frames) {
      RefineFrame c = fr;
      cv::resize(fr.grey, c.grey, cv::Size(w, h), 0, 0, cv::INTER_AREA);
      cv::resize(fr.depth_m, c.depth_m, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
      if (!fr.uncertainty_m.empty()) {
        cv::resize(fr.uncertainty_m, c.uncertainty_m, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
      }
      scaled.frames.push_back(c);
    }
    return scaled;
  }

  // Tries rotations of the newest keyframe about its predecessor (yaw every degree up to
  // init_search_deg either way, pitch -1, 0, +1 deg; the relative translation kept) and keeps
  // the one whose points of the older keyframes, seen in the newest, cost least (mean Huber
  // per residual at the level's resolution). A hypothesis must see at least half the points
  // the current pose sees and beat it by 2 %, so that noise alone never moves the start.
  // Returns the (yaw, pitch) offset taken in degrees ((0, 0): none).
  std::pair<double, double> SearchNewestRotation(const RefineProblem& problem, int level,
                                                 std::vector<FrameBlocks>* blocks) const {
    const size_t last = problem.frames.size() - 1;
    const PinholeCamera& cam = problem.camera;
    const Intrinsics k{cam.fx, cam.fy, cam.cx, cam.cy};
    cv::Mat grey = problem.frames[last].grey.isContinuous() ? problem.frames[last].grey
                                                            : problem.frames[last].grey.clone();
    const Grid grid(grey.ptr<float>(), 0, grey.rows, 0, grey.cols);
    const Interpolator image(grid);
    // As many points as at full resolution: the cell shrinks with the level.
    const std::vector<Point> all = SelectPoints(problem, std::max(o_.cell_px >> level, 4));
    std::vector<Point> points;
    for (const auto& p : all) {
      if (p.host != last) points.push_back(p);
    }
    const ceres::HuberLoss huber(o_.huber);
    const FrameBlocks& prev = (*blocks)[last - 1];
    const Eigen::Quaterniond q_prev(prev.q[3], prev.q[0], prev.q[1], prev.q[2]);
    const FrameBlocks start = (*blocks)[last];
    const Eigen::Quaterniond q_start(start.q[3], start.q[0], start.q[1], start.q[2]);
    const Eigen::Quaterniond q_rel = q_prev.conjugate() * q_start;  // prev_from_newest
    const int cols = grey.cols, rows = grey.rows;
    // Mean robust cost and the number of points seen, for the newest keyframe at `b`.
    const auto cost = [&](const FrameBlocks& b) {
      double sum = 0;
      int seen = 0;
      for (const auto& p : points) {
        const FrameBlocks& h = (*blocks)[p.host];
        const Eigen::Vector3d ray((p.u - k.cx) / k.fx, (p.v - k.cy) / k.fy, 1.0);
        const Eigen::Vector3d x =
            HostToTarget(h.q.data(), h.t.data(), b.q.data(), b.t.data(),
                         Eigen::Vector3d(ray * (std::exp(h.log_scale) / p.rho)));
        if (x.z() < 0.1) continue;
        const double pu = k.fx * x.x() / x.z() + k.cx, pv = k.fy * x.y() / x.z() + k.cy;
        if (pu < 2 || pv < 2 || pu > cols - 3 || pv > rows - 3) continue;
        std::array<double, 8> r{};
        PhotometricCost(&image, k, p.u, p.v, p.values)(h.q.data(), h.t.data(), b.q.data(),
                                                       b.t.data(), h.ab.data(), b.ab.data(), &p.rho,
                                                       &h.log_scale, r.data());
        for (double v : r) {
          double rho[3];
          huber.Evaluate(v * v, rho);
          sum += rho[0];
        }
        ++seen;
      }
      return std::make_pair(seen > 0 ? sum / (8.0 * seen) : HUGE_VAL, seen);
    };
    const auto [start_cost, start_seen] = cost(start);
    double best_cost = start_cost, best_yaw = 0, best_pitch = 0;
    FrameBlocks best = start;
    const double step = M_PI / 180.0;
    const int steps = static_cast<int>(std::floor(o_.init_search_deg));
    for (int yaw = -steps; yaw <= steps; ++yaw) {
      for (int pitch = -1; pitch <= 1; ++pitch) {
        if (yaw == 0 && pitch == 0) continue;
        // The offset acts in the previous keyframe's camera axes (y down: yaw; x: pitch).
        const Eigen::Quaterniond offset = Eigen::AngleAxisd(yaw * step, Eigen::Vector3d::UnitY()) *
                                          Eigen::AngleAxisd(pitch * step, Eigen::Vector3d::UnitX());
        const Eigen::Quaterniond q = (q_prev * offset * q_rel).normalized();
        FrameBlocks b = start;
        b.q = {q.x(), q.y(), q.z(), q.w()};
        const auto [c, seen] = cost(b);
        if (2 * seen >= start_seen && c < best_cost) {
          best_cost = c;
          best_yaw = yaw;
          best_pitch = pitch;
          best = b;
        }
      }
    }
    if (best_cost < 0.98 * start_cost) {
      (*blocks)[last] = best;
      return {best_yaw, best_pitch};
    }
    return {0.0, 0.0};
  }

  // One Gauss-Newton/LM solve at one pyramid level; updates `blocks` when usable.
  bool SolveLevel(const RefineProblem& problem, std::vector<FrameBlocks>* blocks_io,
                  RefineSummary* summary_out) const {
    RefineSummary& summary = *summary_out;
    const auto& frames = problem.frames;
    const size_t n = frames.size();
    std::vector<FrameBlocks> blocks = *blocks_io;
    const PinholeCamera& cam = problem.camera;
    const Intrinsics k{cam.fx, cam.fy, cam.cx, cam.cy};
    std::vector<cv::Mat> grey(n), depth(n);
    std::vector<Grid> image_grids, depth_grids;
    image_grids.reserve(n);
    depth_grids.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      grey[i] = frames[i].grey.isContinuous() ? frames[i].grey : frames[i].grey.clone();
      depth[i] = frames[i].depth_m.isContinuous() ? frames[i].depth_m : frames[i].depth_m.clone();
      image_grids.emplace_back(grey[i].ptr<float>(), 0, grey[i].rows, 0, grey[i].cols);
      depth_grids.emplace_back(depth[i].ptr<float>(), 0, depth[i].rows, 0, depth[i].cols);
    }
    std::vector<std::unique_ptr<Interpolator>> images, depths;
    for (size_t i = 0; i < n; ++i) {
      images.push_back(std::make_unique<Interpolator>(image_grids[i]));
      depths.push_back(std::make_unique<Interpolator>(depth_grids[i]));
    }
    std::vector<Point> points = SelectPoints(problem, o_.cell_px);
    summary.points = static_cast<int>(points.size());
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    // Outlives the problem, which does not own it: a window may have no photometric residual.
    NormalisedHuber huber_loss(o_.huber);
    NormalisedHuber* huber = &huber_loss;
    std::vector<double> abs_residuals;  // at the initial poses, for the noise estimate
    ceres::Problem pb(problem_options);
    ceres::EigenQuaternionManifold quaternion_manifold;
    for (auto& b : blocks) {
      pb.AddParameterBlock(b.q.data(), 4, &quaternion_manifold);
      pb.AddParameterBlock(b.t.data(), 3);
      pb.AddParameterBlock(b.ab.data(), 2);
      pb.AddParameterBlock(&b.log_scale, 1);
    }
    const int rows = frames[0].grey.rows, cols = frames[0].grey.cols;
    for (auto& p : points) {
      pb.AddParameterBlock(&p.rho, 1);
      const FrameBlocks& h = blocks[p.host];
      for (size_t t = 0; t < n; ++t) {
        if (t == p.host) continue;
        // Visibility and occlusion at the initial poses.
        const Eigen::Vector3d ray((p.u - k.cx) / k.fx, (p.v - k.cy) / k.fy, 1.0);
        const Eigen::Vector3d x =
            HostToTarget(h.q.data(), h.t.data(), blocks[t].q.data(), blocks[t].t.data(),
                         Eigen::Vector3d(ray * (std::exp(h.log_scale) / p.rho)));
        if (x.z() < 0.1) continue;
        const double pu = k.fx * x.x() / x.z() + k.cx, pv = k.fy * x.y() / x.z() + k.cy;
        if (pu < 4 || pv < 4 || pu > cols - 5 || pv > rows - 5) continue;
        const double d = std::exp(blocks[t].log_scale) *
                         frames[t].depth_m.at<float>(static_cast<int>(std::lround(pv)),
                                                     static_cast<int>(std::lround(pu)));
        if (d <= 0 || std::abs(x.z() - d) / (x.z() + d) > o_.occlusion_threshold) continue;
        auto* functor = new PhotometricCost(images[t].get(), k, p.u, p.v, p.values);
        if (o_.photometric_sigma <= 0) {
          std::array<double, 8> r{};
          (*functor)(h.q.data(), h.t.data(), blocks[t].q.data(), blocks[t].t.data(), h.ab.data(),
                     blocks[t].ab.data(), &p.rho, &h.log_scale, r.data());
          for (double v : r) abs_residuals.push_back(std::abs(v));
        }
        auto* photo =
            new ceres::AutoDiffCostFunction<PhotometricCost, 8, 4, 3, 4, 3, 2, 2, 1, 1>(functor);
        pb.AddResidualBlock(photo, huber, blocks[p.host].q.data(), blocks[p.host].t.data(),
                            blocks[t].q.data(), blocks[t].t.data(), blocks[p.host].ab.data(),
                            blocks[t].ab.data(), &p.rho, &blocks[p.host].log_scale);
        ++summary.photometric_residuals;
        if (o_.depth_weight > 0) {
          auto* depth =
              new ceres::AutoDiffCostFunction<DepthConsistencyCost, 1, 4, 3, 4, 3, 1, 1, 1>(
                  new DepthConsistencyCost(depths[t].get(), k, p.u, p.v, o_.depth_weight));
          pb.AddResidualBlock(depth, nullptr, blocks[p.host].q.data(), blocks[p.host].t.data(),
                              blocks[t].q.data(), blocks[t].t.data(), &p.rho,
                              &blocks[p.host].log_scale, &blocks[t].log_scale);
          ++summary.depth_residuals;
        }
      }
      if (!pb.HasParameterBlock(&p.rho)) continue;
      if (o_.optimize_depth) {
        const auto& unc = frames[p.host].uncertainty_m;
        const double z = 1.0 / p.rho;
        double sigma_z = 0.05 * z;
        if (!unc.empty()) {
          sigma_z = std::max(
              static_cast<double>(unc.at<float>(static_cast<int>(p.v), static_cast<int>(p.u))),
              0.01 * z);
        }
        const double sigma_rho = sigma_z / (z * z);
        pb.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPrior, 1, 1>(
                                new ScalarPrior(p.rho, o_.depth_prior_weight / sigma_rho)),
                            nullptr, &p.rho);
      } else {
        pb.SetParameterBlockConstant(&p.rho);
      }
    }
    for (size_t i = 1; i < n; ++i) {
      if (!frames[i].has_prior) continue;
      pb.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RelativePosePrior, 6, 4, 3, 4, 3>(
              new RelativePosePrior(frames[i].prior_prev_from_this,
                                    o_.prior_rotation_deg * M_PI / 180.0, o_.prior_translation_m)),
          nullptr, blocks[i - 1].q.data(), blocks[i - 1].t.data(), blocks[i].q.data(),
          blocks[i].t.data());
    }
    // Depth scales: free with a prior, or constant.
    for (size_t i = 1; i < n; ++i) {
      if (o_.depth_scale != "off") {
        const double centre = o_.depth_scale == "chained" ? frames[i].log_depth_scale : 0.0;
        pb.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalarPrior, 1, 1>(
                                new ScalarPrior(centre, 1.0 / o_.depth_scale_prior)),
                            nullptr, &blocks[i].log_scale);
      } else {
        pb.SetParameterBlockConstant(&blocks[i].log_scale);
      }
    }
    // The gauge: the oldest keyframe's pose, exposure and depth scale stay as they are.
    pb.SetParameterBlockConstant(blocks[0].q.data());
    pb.SetParameterBlockConstant(blocks[0].t.data());
    pb.SetParameterBlockConstant(blocks[0].ab.data());
    pb.SetParameterBlockConstant(&blocks[0].log_scale);
    // Photometric noise: given, or robust (1.4826 MAD about 0) from the initial residuals.
    double sigma = o_.photometric_sigma;
    if (sigma <= 0 && !abs_residuals.empty()) {
      auto mid = abs_residuals.begin() + static_cast<std::ptrdiff_t>(abs_residuals.size() / 2);
      std::nth_element(abs_residuals.begin(), mid, abs_residuals.end());
      sigma = std::max(1.4826 * *mid, 0.5);
    }
    if (sigma > 0) huber->set_sigma(sigma);
    int priors = 0;
    for (size_t i = 1; i < n; ++i) priors += frames[i].has_prior ? 1 : 0;
    if (summary.photometric_residuals == 0 && priors == 0) {
      summary.message = "no point of the window is seen by another keyframe";
      return false;
    }

    ceres::Solver::Options options;
    options.max_num_iterations = o_.max_iterations;
    options.num_threads = o_.threads;
    // Poses alone: a few dozen columns against thousands of rows, so the normal equations
    // (J^T J, then a small Cholesky) cost a fraction of a Householder QR of J (measured: the QR
    // was a fifth of the whole run's time).
    options.linear_solver_type =
        o_.optimize_depth ? ceres::DENSE_SCHUR : ceres::DENSE_NORMAL_CHOLESKY;
    options.minimizer_progress_to_stdout = false;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary s;
    ceres::Solve(options, &pb, &s);
    summary.initial_cost = s.initial_cost;
    summary.final_cost = s.final_cost;
    summary.iterations = static_cast<int>(s.iterations.size());
    summary.usable =
        s.IsSolutionUsable() && std::isfinite(s.final_cost) && s.final_cost <= s.initial_cost;
    summary.message = s.BriefReport();
    if (summary.usable) *blocks_io = blocks;
    return true;
  }

  std::vector<Point> SelectPoints(const RefineProblem& problem, int cell_px) const {
    std::vector<Point> points;
    for (size_t h = 0; h < problem.frames.size(); ++h) {
      const RefineFrame& f = problem.frames[h];
      cv::Mat gx, gy, mag;
      cv::Sobel(f.grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
      cv::Sobel(f.grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
      cv::magnitude(gx, gy, mag);
      const int cell = std::max(cell_px, 4);
      for (int y0 = 4; y0 + 4 < f.grey.rows; y0 += cell) {
        for (int x0 = 4; x0 + 4 < f.grey.cols; x0 += cell) {
          float best = static_cast<float>(o_.gradient_threshold);
          int bx = -1, by = -1;
          for (int y = y0; y < std::min(y0 + cell, f.grey.rows - 4); ++y) {
            for (int x = x0; x < std::min(x0 + cell, f.grey.cols - 4); ++x) {
              const float d = f.depth_m.at<float>(y, x);
              if (d <= 0 || d > o_.max_depth_m || !std::isfinite(d)) continue;
              if (mag.at<float>(y, x) > best) {
                best = mag.at<float>(y, x);
                bx = x;
                by = y;
              }
            }
          }
          if (bx < 0) continue;
          Point p;
          p.host = h;
          p.u = bx;
          p.v = by;
          p.rho = 1.0 / f.depth_m.at<float>(by, bx);
          for (size_t i = 0; i < kPattern.size(); ++i) {
            p.values[i] = f.grey.at<float>(by + kPattern[i][1], bx + kPattern[i][0]);
          }
          points.push_back(p);
        }
      }
    }
    return points;
  }

  RefineOptions o_;
};

}  // namespace

std::unique_ptr<WindowRefiner> MakeCeresRefiner(const RefineOptions& options) {
  return std::make_unique<CeresRefiner>(options);
}

}  // namespace devo
