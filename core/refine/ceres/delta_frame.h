// Frame blocks of the window solve as increments about a fixed linearisation point (DSO's
// scheme): Ceres optimises delta (8 numbers, Euclidean to it: no manifold), the state is
// x = x0 [+] delta (FrameManifold::Plus of pose_block.h). Without a manifold Ceres multiplies
// no Jacobian by a PlusJacobian (with that dynamic-size product, its residual-block evaluation
// was a tenth of the window solve),
// and the states x and the right Jacobians of the rotations are computed once per evaluation
// point and frame (DeltaCallback) instead of once per residual block.
//
// DeltaCost wraps a cost over ambient frame blocks whose Jacobians are in pose_block.h's layout
// (PhotometricCost, TangentCost, MarginalPriorCost) and gives them with respect to delta:
// d x / d delta is the tangent at x times blockdiag(I3, Jr(delta_w), I2), with Jr the right
// Jacobian of SO(3) (q0 Exp(w + e) = q0 Exp(w) Exp(Jr(w) e) to first order), exact.
#pragma once

#include <ceres/ceres.h>
#include <ceres/evaluation_callback.h>
#include <ceres/iteration_callback.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/refine/ceres/photometric_cost.h"
#include "core/refine/ceres/pose_block.h"

namespace devo {

using FrameDelta = std::array<double, kFrameTangent>;

/// Right Jacobian of SO(3) at the rotation vector w.
Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& w);

/// One keyframe of the window: the linearisation point, the increment Ceres optimises, and
/// the state and right Jacobian at the increment they were computed for.
struct DeltaFrame {
  FrameBlock x0{};
  FrameDelta delta{};  ///< the parameter block
  FrameDelta at{};     ///< the increment `x` and `jr` belong to
  FrameBlock x{};
  Eigen::Matrix3d jr = Eigen::Matrix3d::Identity();
  /// Set by DeltaCallback for an evaluation whose Jacobians the solver will not use (the
  /// last iteration's): the residuals give zeros for them and skip their arithmetic.
  bool jacobians_unused = false;
  /// Counts the Update()s: what a RelativeCache holds belongs to one value of it per frame.
  uint64_t generation = 0;

  explicit DeltaFrame(const FrameBlock& linearisation_point = {});
  /// x and jr at the current delta.
  void Update();
};

/// Keeps every frame's x and jr at Ceres' evaluation point (Problem::Options::
/// evaluation_callback). The frames must not move while the problem lives.
///
/// With SkipUnusedJacobians it is also the solve's iteration callback and marks the last
/// Jacobian evaluation as unused: Ceres' trust-region
/// loop evaluates the Jacobian after every accepted step, the step of the last iteration
/// included, then stops on the iteration limit before any use of it (one evaluation in four
/// with 3 iterations). The solution is the same bit for bit (test
/// DeltaFrame.SkippingTheLastJacobianChangesNothing).
class DeltaCallback final : public ceres::EvaluationCallback, public ceres::IterationCallback {
 public:
  explicit DeltaCallback(std::vector<DeltaFrame>* frames) : frames_(frames) {}
  /// Registers this as an iteration callback of `options`, whose max_num_iterations (set
  /// before the call) is the limit after which an evaluation's Jacobians go unused.
  void SkipUnusedJacobians(ceres::Solver::Options* options) {
    max_iterations_ = options->max_num_iterations;
    options->callbacks.push_back(this);
  }
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override;
  /// Jacobian evaluations marked unused so far.
  int skipped() const { return skipped_; }

 private:
  std::vector<DeltaFrame>* frames_;
  int max_iterations_ = 0;  ///< 0: never mark an evaluation unused
  int completed_ = 0;       ///< iterations finished (their callbacks run), iteration 0 included
  int skipped_ = 0;
};

/// The host-to-target motion of one (host, target) pair of frames at their cached states,
/// computed by the first residual of the pair evaluated there and read by the others (a
/// solve's residuals share a few dozen pairs). Not for residuals evaluated by several threads
/// at once.
class RelativeCache {
 public:
  RelativeCache(const DeltaFrame* host, const DeltaFrame* target) : host_(host), target_(target) {}
  /// PhotometricCost::RelativeOf(host->x, target->x).
  const PhotometricCost::Relative& Get() const {
    if (!valid_ || host_at_ != host_->generation || target_at_ != target_->generation) {
      value_ = PhotometricCost::RelativeOf(host_->x.data(), target_->x.data());
      host_at_ = host_->generation;
      target_at_ = target_->generation;
      valid_ = true;
    }
    return value_;
  }

 private:
  const DeltaFrame* host_;
  const DeltaFrame* target_;
  mutable PhotometricCost::Relative value_{};
  mutable uint64_t host_at_ = 0, target_at_ = 0;
  mutable bool valid_ = false;
};

/// `inner` (owned) over ambient blocks, with the blocks named in `frames` (nullptr: not a
/// frame, passed through) replaced by their increments. Where the increment given differs
/// from the one the frame's cache holds (an evaluation outside Ceres' callback), x and jr
/// are computed on the spot, so that the cache only ever saves time.
class DeltaCost final : public ceres::CostFunction {
 public:
  DeltaCost(ceres::CostFunction* inner, std::vector<const DeltaFrame*> frames);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::vector<const DeltaFrame*> frames_;
};

/// PhotometricCost over the increments of its host and target frames: the residual of the
/// window's hot loop, with the cost held by value and its two frames by pointer (a generic
/// DeltaCost reaches its inner cost and its frame list through two more allocations). It
/// keeps the image samples of its last evaluation with the parameters they were taken at:
/// Levenberg-Marquardt evaluates the Jacobian at the point whose residuals it has just
/// evaluated (an accepted step; the first point after the window's noise estimate), and
/// then the samples, the costliest part (cache misses in the target image), are reused. So
/// one object must not be evaluated by two threads at once (Ceres evaluates a residual block
/// on one thread).
class DeltaPhotometricCost final
    : public ceres::SizedCostFunction<8, kFrameTangent, kFrameTangent, 1> {
 public:
  /// The arguments of PhotometricCost, then the host's and the target's frames, and where
  /// given, the pair's cache (over the same two frames; it must outlive the cost).
  DeltaPhotometricCost(const cv::Mat* target_image, const PinholeCamera& camera, double u, double v,
                       const std::array<double, 8>& host_values, const DeltaFrame* host,
                       const DeltaFrame* target, const RelativeCache* relative = nullptr);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  PhotometricCost cost_;
  const DeltaFrame* host_;
  const DeltaFrame* target_;
  const RelativeCache* relative_;
  // The last evaluation's samples and its parameters (host and target increments, rho).
  mutable PhotometricCost::Samples samples_;
  mutable std::array<double, 2 * kFrameTangent + 1> sampled_at_;
  mutable bool have_samples_ = false;
};

/// DeltaPhotometricCost with its host frame and inverse depth held constant: the residual over
/// the target frame's increment alone (the frame tracker's). A constant parameter block per
/// point would cost Ceres a block of bookkeeping each; the values are the same.
class DeltaTargetPhotometricCost final : public ceres::SizedCostFunction<8, kFrameTangent> {
 public:
  /// The arguments of DeltaPhotometricCost and the point's inverse depth; `host` must stay at
  /// a zero increment.
  DeltaTargetPhotometricCost(const cv::Mat* target_image, const PinholeCamera& camera, double u,
                             double v, const std::array<double, 8>& host_values,
                             const DeltaFrame* host, const DeltaFrame* target, double rho,
                             const RelativeCache* relative = nullptr);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  DeltaPhotometricCost cost_;
  const DeltaFrame* host_;
  double rho_;
};

}  // namespace devo
