#include "core/refine/ceres/delta_frame.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace devo {
namespace {

bool SameDelta(const double* a, const FrameDelta& b) { return std::equal(b.begin(), b.end(), a); }

void StateAt(const FrameBlock& x0, const double* delta, FrameBlock* x, Eigen::Matrix3d* jr) {
  FrameManifold().Plus(x0.data(), delta, x->data());
  *jr = RightJacobianSO3(Eigen::Vector3d(delta[3], delta[4], delta[5]));
}

// A frame's state at the increment `delta`: the cached one where it belongs to it, else
// computed into `own` (an evaluation away from the callback's point).
void Resolve(const DeltaFrame& f, const double* delta, const double** x, const Eigen::Matrix3d** jr,
             FrameBlock* own_x, Eigen::Matrix3d* own_jr) {
  if (SameDelta(delta, f.at)) {
    *x = f.x.data();
    *jr = &f.jr;
    return;
  }
  StateAt(f.x0, delta, own_x, own_jr);
  *x = own_x->data();
  *jr = own_jr;
}

// rows x 9 Jacobian over the ambient frame block (pose_block.h's layout) to rows x 8 over
// the increment: the rotation's columns times jr, the quaternion's w column dropped.
void ToDeltaJacobian(const double* ambient, size_t rows, const Eigen::Matrix3d& jr, double* out) {
  for (size_t r = 0; r < rows; ++r) {
    const double* a = ambient + r * kFrameSize;
    double* o = out + r * kFrameTangent;
    o[0] = a[0];
    o[1] = a[1];
    o[2] = a[2];
    for (int c = 0; c < 3; ++c) o[3 + c] = a[3] * jr(0, c) + a[4] * jr(1, c) + a[5] * jr(2, c);
    o[6] = a[7];
    o[7] = a[8];
  }
}

// Whether the solver will not use this evaluation's Jacobians (DeltaCallback marks every
// frame alike).
bool AnyUnused(const std::vector<const DeltaFrame*>& frames) {
  return std::any_of(frames.begin(), frames.end(),
                     [](const DeltaFrame* f) { return f != nullptr && f->jacobians_unused; });
}

// Zeros in every Jacobian asked for (an evaluation whose Jacobians go unused).
void ZeroJacobians(const ceres::CostFunction& cost, double** jacobians) {
  const auto& sizes = cost.parameter_block_sizes();
  for (size_t i = 0; i < sizes.size(); ++i) {
    if (jacobians[i] != nullptr) {
      std::fill_n(jacobians[i],
                  static_cast<size_t>(cost.num_residuals()) * static_cast<size_t>(sizes[i]), 0.0);
    }
  }
}

}  // namespace

Eigen::Matrix3d RightJacobianSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const Eigen::Matrix3d k = Hat(w);
  if (theta2 < 1e-10) return Eigen::Matrix3d::Identity() - 0.5 * k + (k * k) / 6.0;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(theta)) / theta2 * k +
         (theta - std::sin(theta)) / (theta2 * theta) * (k * k);
}

DeltaFrame::DeltaFrame(const FrameBlock& linearisation_point) : x0(linearisation_point) {
  Update();
}

void DeltaFrame::Update() {
  StateAt(x0, delta.data(), &x, &jr);
  at = delta;
  ++generation;
}

void DeltaCallback::PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) {
  // Iteration k's Jacobian evaluation (after its accepted step) comes before its callback, so
  // k = completed_ there; in the last iteration (k = max_iterations) it is never used.
  const bool unused = evaluate_jacobians && max_iterations_ > 0 && completed_ >= max_iterations_;
  skipped_ += unused ? 1 : 0;
  for (auto& f : *frames_) {
    if (new_evaluation_point) f.Update();
    f.jacobians_unused = unused;
  }
}

ceres::CallbackReturnType DeltaCallback::operator()(const ceres::IterationSummary& /*summary*/) {
  ++completed_;
  return ceres::SOLVER_CONTINUE;
}

DeltaCost::DeltaCost(ceres::CostFunction* inner, std::vector<const DeltaFrame*> frames)
    : inner_(inner), frames_(std::move(frames)) {
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (frames_[i] != nullptr) (*mutable_parameter_block_sizes())[i] = kFrameTangent;
  }
}

bool DeltaCost::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  // Off the hot path (priors, depth residuals): plain vectors.
  const size_t n = frames_.size();
  std::vector<const double*> params(n);
  std::vector<const Eigen::Matrix3d*> jr(n, nullptr);
  std::vector<std::pair<FrameBlock, Eigen::Matrix3d>> own(n);
  for (size_t i = 0; i < n; ++i) {
    if (frames_[i] == nullptr) {
      params[i] = parameters[i];
    } else {
      Resolve(*frames_[i], parameters[i], &params[i], &jr[i], &own[i].first, &own[i].second);
    }
  }
  const auto rows = static_cast<size_t>(num_residuals());
  if (jacobians != nullptr && AnyUnused(frames_)) {
    ZeroJacobians(*this, jacobians);
    jacobians = nullptr;
  }
  if (jacobians == nullptr) return inner_->Evaluate(params.data(), residuals, nullptr);
  std::vector<std::vector<double>> ambient(n);
  std::vector<double*> inner(n);
  for (size_t i = 0; i < n; ++i) {
    if (frames_[i] != nullptr && jacobians[i] != nullptr) {
      ambient[i].resize(rows * kFrameSize);
      inner[i] = ambient[i].data();
    } else {
      inner[i] = jacobians[i];
    }
  }
  if (!inner_->Evaluate(params.data(), residuals, inner.data())) return false;
  for (size_t i = 0; i < n; ++i) {
    if (!ambient[i].empty()) ToDeltaJacobian(ambient[i].data(), rows, *jr[i], jacobians[i]);
  }
  return true;
}

DeltaPhotometricCost::DeltaPhotometricCost(const cv::Mat* target_image, const PinholeCamera& camera,
                                           double u, double v,
                                           const std::array<double, 8>& host_values,
                                           const DeltaFrame* host, const DeltaFrame* target,
                                           const RelativeCache* relative)
    : cost_(target_image, camera, u, v, host_values),
      host_(host),
      target_(target),
      relative_(relative) {}

bool DeltaPhotometricCost::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const double* params[3];
  const Eigen::Matrix3d* jr[2];
  FrameBlock own_x[2];
  Eigen::Matrix3d own_jr[2];
  Resolve(*host_, parameters[0], &params[0], &jr[0], &own_x[0], &own_jr[0]);
  Resolve(*target_, parameters[1], &params[1], &jr[1], &own_x[1], &own_jr[1]);
  params[2] = parameters[2];
  constexpr size_t kRhoAt = 2 * static_cast<size_t>(kFrameTangent);  // rho's place in sampled_at_
  const bool reuse = have_samples_ &&
                     std::equal(parameters[0], parameters[0] + kFrameTangent, sampled_at_.data()) &&
                     std::equal(parameters[1], parameters[1] + kFrameTangent,
                                sampled_at_.data() + kFrameTangent) &&
                     parameters[2][0] == sampled_at_[kRhoAt];
  if (!reuse) {
    std::copy(parameters[0], parameters[0] + kFrameTangent, sampled_at_.data());
    std::copy(parameters[1], parameters[1] + kFrameTangent, sampled_at_.data() + kFrameTangent);
    sampled_at_[kRhoAt] = parameters[2][0];
    have_samples_ = true;
  }
  if (jacobians != nullptr && host_->jacobians_unused) {
    ZeroJacobians(*this, jacobians);
    jacobians = nullptr;
  }
  // Both frames at their cached states: the pair's motion is the cache's.
  PhotometricCost::Relative own;
  const PhotometricCost::Relative* rel = &own;
  if (relative_ != nullptr && params[0] == host_->x.data() && params[1] == target_->x.data()) {
    rel = &relative_->Get();
  } else {
    own = PhotometricCost::RelativeOf(params[0], params[1]);
  }
  const double rho = params[2][0];
  if (jacobians == nullptr) {
    return cost_.EvaluateWithSamples(*rel, rho, residuals, nullptr, &samples_, reuse);
  }
  double ambient[2][8 * kFrameSize];
  double* inner[3] = {jacobians[0] != nullptr ? ambient[0] : nullptr,
                      jacobians[1] != nullptr ? ambient[1] : nullptr, jacobians[2]};
  if (!cost_.EvaluateWithSamples(*rel, rho, residuals, inner, &samples_, reuse)) return false;
  for (size_t b = 0; b < 2; ++b) {
    if (jacobians[b] != nullptr) ToDeltaJacobian(ambient[b], 8, *jr[b], jacobians[b]);
  }
  return true;
}

DeltaTargetPhotometricCost::DeltaTargetPhotometricCost(
    const cv::Mat* target_image, const PinholeCamera& camera, double u, double v,
    const std::array<double, 8>& host_values, const DeltaFrame* host, const DeltaFrame* target,
    double rho, const RelativeCache* relative)
    : cost_(target_image, camera, u, v, host_values, host, target, relative),
      host_(host),
      rho_(rho) {}

bool DeltaTargetPhotometricCost::Evaluate(double const* const* parameters, double* residuals,
                                          double** jacobians) const {
  const double* params[3] = {host_->delta.data(), parameters[0], &rho_};
  if (jacobians == nullptr) return cost_.Evaluate(params, residuals, nullptr);
  double* inner[3] = {nullptr, jacobians[0], nullptr};
  return cost_.Evaluate(params, residuals, inner);
}

}  // namespace devo
