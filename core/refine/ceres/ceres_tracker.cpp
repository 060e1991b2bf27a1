// The Ceres implementation of FrameTracker: per pyramid level one small problem (the frame's
// frame block, pose and exposure; the keyframe's and the points' inverse depths constant) of
// analytic photometric residuals (photometric_cost.h).
#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "core/common/error.h"
#include "core/refine/ceres/delta_frame.h"
#include "core/refine/ceres/photometric_cost.h"
#include "core/refine/ceres/pose_block.h"
#include "core/refine/frame_tracker.h"

namespace devo {
namespace {

// A start (a rotation hypothesis, or the guess against the hypothesis' solve) replaces
// another only where its cost is below this share of the other's.
constexpr double kClearlyCheaper = 0.98;

struct LevelPoint {
  double u, v;
  std::array<double, 8> host;
  double rho;
};

class CeresTracker final : public FrameTracker {
 public:
  explicit CeresTracker(const TrackOptions& o) : o_(o) {}

  using FrameTracker::Track;
  TrackResult Track(const KeyframeData& kf, double kf_a, double kf_b,
                    const std::vector<PyramidLevel>& frame, const Pose& keyframe_from_frame,
                    double a, double b, const std::vector<Pose>& alternatives) const override {
    TrackResult out;
    const int levels =
        std::min({o_.levels, static_cast<int>(frame.size()), static_cast<int>(kf.pyramid.size())});
    DEVO_CHECK(levels >= 1, "the tracker needs a pyramid");
    const FrameBlock host = ToFrameBlock(Pose::Identity(), std::log(std::max(kf_a, 1e-6)), kf_b);
    const double log_a = std::log(std::max(a, 1e-6));
    const auto at = [&](const Pose& p) { return ToFrameBlock(p, log_a, b); };
    const int coarsest = levels - 1;
    Pose start = keyframe_from_frame;
    if (!alternatives.empty()) {
      const auto pts = LevelPoints(kf, coarsest);
      auto [best, seen0] = Cost(pts, frame[coarsest], host, at(start));
      for (size_t i = 0; i < alternatives.size(); ++i) {
        const auto [c, seen] = Cost(pts, frame[coarsest], host, at(alternatives[i]));
        if (2 * seen >= seen0 && c < best) {
          best = c;
          start = alternatives[i];
          out.start = static_cast<int>(i) + 1;
        }
      }
    }
    FrameBlock pose = at(start);
    std::optional<FrameBlock> moved_from;  // the start before the search moved it
    const auto finest = LevelPoints(kf, 0);
    const double guess_cost = Cost(finest, frame[0], host, pose).first;
    if (o_.search_deg > 0) {
      const auto pts = LevelPoints(kf, coarsest);
      const auto [c0, seen0] = Cost(pts, frame[coarsest], host, pose);
      double best = c0;
      FrameBlock best_pose = pose;
      const Pose& guess = start;
      const int steps = static_cast<int>(std::floor(o_.search_deg));
      for (int yaw = -steps; yaw <= steps; ++yaw) {
        for (int pitch = -1; pitch <= 1; ++pitch) {
          if (yaw == 0 && pitch == 0) continue;
          // The offset acts in the keyframe's camera axes (y down: yaw; x: pitch).
          Pose off = Pose::Identity();
          off.topLeftCorner<3, 3>() =
              (Eigen::AngleAxisd(yaw * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
               Eigen::AngleAxisd(pitch * M_PI / 180.0, Eigen::Vector3d::UnitX()))
                  .toRotationMatrix();
          Pose hyp = guess;
          hyp.topLeftCorner<3, 3>() = off.topLeftCorner<3, 3>() * guess.topLeftCorner<3, 3>();
          const FrameBlock hb = at(hyp);
          const auto [c, seen] = Cost(pts, frame[coarsest], host, hb);
          if (2 * seen >= seen0 && c < best) {
            best = c;
            best_pose = hb;
            out.search_yaw_deg = yaw;
            out.search_pitch_deg = pitch;
          }
        }
      }
      if (best < kClearlyCheaper * c0) {
        moved_from = pose;
        pose = best_pose;
      } else {
        out.search_yaw_deg = out.search_pitch_deg = 0;
      }
    }
    std::string failed;
    const bool solved = SolvePyramid(kf, frame, host, coarsest, &pose, &failed);
    if (moved_from) {
      // The hypotheses were ranked by their cost before any solve, on the coarsest level: a
      // start that looks cheaper there can still end in a worse minimum (on the KITTI excerpt,
      // a 1-degree yaw that ended with half the inliers and kept the trajectory 1.4 degrees
      // off). The guess is solved too, and the lower final cost at full resolution decides
      // (DSO tracks each hypothesis through the pyramid and keeps the best), by the margin the
      // search itself asks for: near-ties stay with the search.
      FrameBlock from_guess = *moved_from;
      std::string guess_failed;
      if (SolvePyramid(kf, frame, host, coarsest, &from_guess, &guess_failed) &&
          (!solved || Cost(finest, frame[0], host, from_guess).first <
                          kClearlyCheaper * Cost(finest, frame[0], host, pose).first)) {
        pose = from_guess;
        out.search_yaw_deg = out.search_pitch_deg = 0;
        failed.clear();
      }
    }
    if (!failed.empty()) {
      out.message = failed;
      return out;
    }
    // Quality at the finest level.
    int seen = 0, inliers = 0, residuals = 0;
    double sum = 0;
    const auto rel = PhotometricCost::RelativeOf(host.data(), pose.data());
    for (const auto& p : finest) {
      double r[8];
      if (!Residuals(p, frame[0], rel, r)) continue;
      ++seen;
      for (double v : r) {
        ++residuals;
        inliers += std::abs(v) < o_.huber ? 1 : 0;
        sum += std::min(v * v, o_.huber * o_.huber);
      }
    }
    out.points = seen;
    out.rmse = residuals > 0 ? std::sqrt(sum / residuals) : 0;
    out.inlier_share = residuals > 0 ? static_cast<double>(inliers) / residuals : 0;
    out.keyframe_from_frame = FromBlock(pose.data());
    out.a = std::exp(pose[7]);
    out.b = pose[8];
    // The affine model can explain any frame by a gain near 0 (a black or flat frame): an
    // exposure far from the guess's is a failure too.
    const double exposure_jump = std::abs(pose[7] - log_a);
    // A solve that ends costlier than its start at full resolution went astray (the mean
    // Huber cost per residual, over the points each sees).
    const double final_cost = Cost(finest, frame[0], host, pose).first;
    out.cost = final_cost;
    out.ok = seen >= o_.min_points && out.inlier_share >= o_.min_inlier_share &&
             exposure_jump <= o_.max_exposure_log && final_cost <= guess_cost;
    if (!out.ok) {
      out.message = seen < o_.min_points                     ? "too few points seen"
                    : out.inlier_share < o_.min_inlier_share ? "too few inliers"
                    : exposure_jump > o_.max_exposure_log    ? "exposure jumped off the guess"
                                                             : "costlier than the guess";
    }
    return out;
  }

 private:
  // Coarse to fine from `pose`; false with the reason in `failed` where a level's solve fails.
  bool SolvePyramid(const KeyframeData& kf, const std::vector<PyramidLevel>& frame,
                    const FrameBlock& host, int coarsest, FrameBlock* pose,
                    std::string* failed) const {
    for (int level = coarsest; level >= 0; --level) {
      if (!Solve(LevelPoints(kf, level), frame[level], host, pose)) {
        *failed = "the solve failed at level " + std::to_string(level);
        return false;
      }
    }
    return true;
  }

  static std::vector<LevelPoint> LevelPoints(const KeyframeData& kf, int level) {
    std::vector<LevelPoint> out;
    for (const auto& p : kf.points) {
      out.push_back(
          {AtLevel(p.u, level), AtLevel(p.v, level), PatternAtLevel(kf, p, level), p.rho});
    }
    return out;
  }

  // The 8 residuals of point p at the frames' relative motion `rel`; false where it is not
  // seen (behind the camera or outside the image).
  static bool Residuals(const LevelPoint& p, const PyramidLevel& level,
                        const PhotometricCost::Relative& rel, double r[8]) {
    return PhotometricCost(&level.igg, level.camera, p.u, p.v, p.host).Residuals(rel, p.rho, r);
  }

  // Mean Huber cost per residual and the number of points seen.
  std::pair<double, int> Cost(const std::vector<LevelPoint>& pts, const PyramidLevel& level,
                              const FrameBlock& host, const FrameBlock& frame) const {
    const ceres::HuberLoss huber(o_.huber);
    const auto rel = PhotometricCost::RelativeOf(host.data(), frame.data());
    double sum = 0;
    int seen = 0;
    for (const auto& p : pts) {
      double r[8];
      if (!Residuals(p, level, rel, r)) continue;
      ++seen;
      for (double v : r) {
        double h[3];
        huber.Evaluate(v * v, h);
        sum += h[0];
      }
    }
    return {seen > 0 ? sum / (8.0 * seen) : HUGE_VAL, seen};
  }

  // The frame's increment about its state (delta_frame.h), the keyframe's constant.
  bool Solve(const std::vector<LevelPoint>& pts, const PyramidLevel& level, FrameBlock host,
             FrameBlock* frame) const {
    std::vector<DeltaFrame> d{DeltaFrame(host), DeltaFrame(*frame)};
    DeltaCallback callback(&d);
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.evaluation_callback = &callback;
    ceres::HuberLoss huber(o_.huber);
    ceres::Problem pb(po);
    // The keyframe's block and the points' inverse depths are constants of the costs: the
    // problem's one parameter block is the frame's increment.
    pb.AddParameterBlock(d[1].delta.data(), kFrameTangent);
    const auto rel = PhotometricCost::RelativeOf(host.data(), frame->data());
    const RelativeCache pair(&d[0], &d[1]);  // one thread evaluates
    int added = 0;
    for (const auto& p : pts) {
      // Only points seen at the start (the cost is 0 elsewhere).
      double r[8];
      if (!Residuals(p, level, rel, r)) continue;
      pb.AddResidualBlock(new DeltaTargetPhotometricCost(&level.igg, level.camera, p.u, p.v, p.host,
                                                         &d[0], &d[1], p.rho, &pair),
                          &huber, d[1].delta.data());
      ++added;
    }
    if (added < 8) return false;
    ceres::Solver::Options options;
    options.max_num_iterations = o_.max_iterations;
    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.jacobi_scaling = false;  // the same steps under Levenberg-Marquardt's damping
    options.num_threads = 1;
    options.logging_type = ceres::SILENT;
    callback.SkipUnusedJacobians(&options);  // the last iteration's Jacobian goes unused
    ceres::Solver::Summary s;
    ceres::Solve(options, &pb, &s);
    d[1].Update();  // at the solution
    *frame = d[1].x;
    return s.IsSolutionUsable() && std::isfinite(s.final_cost);
  }

  TrackOptions o_;
};

}  // namespace

std::unique_ptr<FrameTracker> MakeCeresTracker(const TrackOptions& options) {
  return std::make_unique<CeresTracker>(options);
}

}  // namespace devo
