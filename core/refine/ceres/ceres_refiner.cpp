// The Ceres implementation of WindowRefiner (see core/refine/window_refiner.h for the model).
// Each keyframe is one frame block (pose and exposure (log a, b), FrameManifold in
// pose_block.h), inverse depths one scalar per point; the photometric residuals have analytic
// Jacobians (photometric_cost.h), the inverse depths are eliminated by Ceres' Schur solver, and the
// keyframe leaving the window is marginalised into a prior (marginalization.h).
#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <utility>

#include "core/common/error.h"
#include "core/refine/ceres/delta_frame.h"
#include "core/refine/ceres/marginal_prior_cost.h"
#include "core/refine/ceres/photometric_cost.h"
#include "core/refine/ceres/pose_block.h"
#include "core/refine/window_refiner.h"

namespace devo {
namespace {

using Grid = ceres::Grid2D<float, 1>;
using Interpolator = ceres::BiCubicInterpolator<Grid>;

// Interpolated depths below this (metres) count as "no depth".
constexpr double kMinDepthM = 0.05;

template <typename T>
Eigen::Matrix<T, 3, 1> HostToTarget(const T* ph, const T* pt, const Eigen::Matrix<T, 3, 1>& x) {
  const Eigen::Quaternion<T> qh(ph[6], ph[3], ph[4], ph[5]), qt(pt[6], pt[3], pt[4], pt[5]);
  const Eigen::Matrix<T, 3, 1> th(ph[0], ph[1], ph[2]), tt(pt[0], pt[1], pt[2]);
  return qt.conjugate() * (qh * x + th - tt);
}

// Relative depth consistency of a point against the target's depth map (automatic
// differentiation over the ambient pose blocks; wrapped by TangentCost).
struct DepthConsistencyCost {
  DepthConsistencyCost(const Interpolator* depth, const PinholeCamera& k, double u, double v,
                       double weight)
      : depth_(depth), k_(k), u_(u), v_(v), w_(weight) {}
  template <typename T>
  bool operator()(const T* ph, const T* pt, const T* rho, T* residual) const {
    const Eigen::Matrix<T, 3, 1> ray(T((u_ - k_.cx) / k_.fx), T((v_ - k_.cy) / k_.fy), T(1.0));
    const Eigen::Matrix<T, 3, 1> x = HostToTarget(ph, pt, Eigen::Matrix<T, 3, 1>(ray / rho[0]));
    const T z = x.z() < T(1e-3) ? T(1e-3) : x.z();
    T d;
    depth_->Evaluate(T(k_.fy) * x.y() / z + T(k_.cy), T(k_.fx) * x.x() / z + T(k_.cx), &d);
    if (d < T(kMinDepthM)) {
      residual[0] = T(0.0);
      return true;
    }
    residual[0] = T(w_) * (z - d) / (z + d);
    return true;
  }

 private:
  const Interpolator* depth_;
  PinholeCamera k_;
  double u_, v_, w_;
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
  bool operator()(const T* pp, const T* pc, T* residual) const {
    const Eigen::Quaternion<T> q_p(pp[6], pp[3], pp[4], pp[5]), q_c(pc[6], pc[3], pc[4], pc[5]);
    const Eigen::Matrix<T, 3, 1> t_p(pp[0], pp[1], pp[2]), t_c(pc[0], pc[1], pc[2]);
    const Eigen::Quaternion<T> q_rel = q_p.conjugate() * q_c;
    const Eigen::Matrix<T, 3, 1> t_rel = q_p.conjugate() * (t_c - t_p);
    const Eigen::Quaternion<T> q_m = q_meas_.cast<T>();
    const Eigen::Quaternion<T> q_e = q_m.conjugate() * q_rel;
    const Eigen::Matrix<T, 3, 1> t_e = q_m.conjugate() * (t_rel - t_meas_.cast<T>());
    const T sign = q_e.w() < T(0) ? T(-1) : T(1);
    for (int i = 0; i < 3; ++i) residual[i] = sign * T(2.0 / sr_) * q_e.vec()[i];
    for (int i = 0; i < 3; ++i) residual[3 + i] = t_e[i] / T(st_);
    return true;
  }

 private:
  Eigen::Quaterniond q_meas_;
  Eigen::Vector3d t_meas_;
  double sr_, st_;
};

// w (x - x0) on one scalar: the inverse-depth prior.
class ScalarPrior final : public ceres::SizedCostFunction<1, 1> {
 public:
  ScalarPrior(double x0, double weight) : x0_(x0), w_(weight) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    r[0] = w_ * (p[0][0] - x0_);
    if (j != nullptr && j[0] != nullptr) j[0][0] = w_;
    return true;
  }

 private:
  double x0_, w_;
};

// Huber on the photometric residuals in grey levels, divided by the variance sigma^2 of the
// window's photometric noise, so that they weigh against the priors (in units of their sigmas).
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

// One residual of the window, kept so that the marginalisation can evaluate it again.
struct Term {
  ceres::CostFunction* cost;        // owned by the problem
  const ceres::LossFunction* loss;  // may be null
  std::vector<double*> params;
};

// The inverse depths of all points of the window in one array, frame by frame: Ceres orders
// the blocks of an elimination group by their addresses, so they must follow the points'
// order in every run (separate allocations did not: runs with the window on a worker thread
// differed in the last digits, and then more).
struct InverseDepths {
  std::vector<double> values;
  std::vector<size_t> offset;  // frames + 1
  size_t size(size_t h) const { return offset[h + 1] - offset[h]; }
  double& at(size_t h, size_t k) { return values[offset[h] + k]; }
};

// A keyframe's pose and exposure in one block (pose_block.h).
using FrameState = FrameBlock;

std::vector<FrameState> StatesOf(const std::vector<RefineFrame>& frames) {
  std::vector<FrameState> states(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    states[i] =
        ToFrameBlock(frames[i].world_from_cam, std::log(std::max(frames[i].a, 1e-6)), frames[i].b);
  }
  return states;
}

// The keyframes' depth maps as Ceres interpolators (for the depth-consistency residuals).
struct DepthMaps {
  explicit DepthMaps(const std::vector<RefineFrame>& frames) {
    grids.reserve(frames.size());
    for (const auto& f : frames) {
      const cv::Mat& d = f.data->depth_m;
      grids.emplace_back(d.ptr<float>(), 0, d.rows, 0, d.cols);
      maps.push_back(std::make_unique<Interpolator>(grids.back()));
    }
  }
  DepthMaps(const DepthMaps&) = delete;
  DepthMaps& operator=(const DepthMaps&) = delete;
  std::vector<Grid> grids;
  std::vector<std::unique_ptr<Interpolator>> maps;
};

// A problem over the keyframes' frame blocks that owns its cost functions only.
std::unique_ptr<ceres::Problem> NewProblem(std::vector<FrameState>* states,
                                           ceres::Manifold* manifold) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  auto pb = std::make_unique<ceres::Problem>(po);
  for (auto& f : *states) pb->AddParameterBlock(f.data(), kFrameSize, manifold);
  return pb;
}

// A problem over the keyframes' increments (delta_frame.h), kept current by `callback`.
std::unique_ptr<ceres::Problem> NewDeltaProblem(std::vector<DeltaFrame>* deltas,
                                                DeltaCallback* callback) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.evaluation_callback = callback;
  auto pb = std::make_unique<ceres::Problem>(po);
  for (auto& f : *deltas) pb->AddParameterBlock(f.delta.data(), kFrameTangent);
  return pb;
}

constexpr size_t kNotAFrame = static_cast<size_t>(-1);

// The keyframes' increments of a solve over them, with each (host, target) pair's cache at
// [host * n + target] (null: none).
struct Deltas {
  std::vector<DeltaFrame>* frames;
  const std::vector<RelativeCache>* pairs;
};

// `cost` over ambient frame blocks as it is, or, with `deltas`, wrapped to take the keyframes'
// increments; `frames` names the keyframe of each parameter block (kNotAFrame: not a frame).
ceres::CostFunction* Framed(ceres::CostFunction* cost, const std::vector<size_t>& frames,
                            std::vector<DeltaFrame>* deltas) {
  if (deltas == nullptr) return cost;
  std::vector<const DeltaFrame*> f;
  f.reserve(frames.size());
  for (size_t i : frames) f.push_back(i == kNotAFrame ? nullptr : &(*deltas)[i]);
  return new DeltaCost(cost, std::move(f));
}

// Keyframe i's parameter block: its increment with `deltas`, else its ambient state in `s`.
double* Block(size_t i, std::vector<FrameState>* s, std::vector<DeltaFrame>* deltas) {
  return deltas != nullptr ? (*deltas)[i].delta.data() : (*s)[i].data();
}

// The parameter blocks of keyframes `frames` (Block of each).
std::vector<double*> Blocks(const std::vector<size_t>& frames, std::vector<FrameState>* s,
                            std::vector<DeltaFrame>* deltas) {
  std::vector<double*> out;
  out.reserve(frames.size());
  for (size_t i : frames) out.push_back(Block(i, s, deltas));
  return out;
}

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
    const int levels = std::max(o_.pyramid_levels, 1);
    for (auto& f : frames) {
      if (f.data == nullptr) {
        DEVO_CHECK(f.grey.type() == CV_32FC1, "grey must be CV_32F");
        f.data = BuildKeyframeData(f.grey, f.depth_m, f.uncertainty_m, problem->camera, levels,
                                   o_.points());
      }
      DEVO_CHECK(static_cast<int>(f.data->pyramid.size()) >= levels,
                 "a keyframe's pyramid has fewer levels than the window solve uses");
    }
    std::vector<FrameState> states = StatesOf(frames);
    InverseDepths rho;
    rho.offset.push_back(0);
    for (size_t i = 0; i < n; ++i) {
      for (const auto& p : frames[i].data->points) rho.values.push_back(p.rho);
      rho.offset.push_back(rho.values.size());
    }
    summary.prior_rows = static_cast<int>(problem->prior.jacobian.rows());
    bool ok = true;
    double sigma = 1;  // the photometric sigma of the last solve (the marginalisation's too)
    for (int level = levels - 1; level >= 0 && ok; --level) {
      RefineSummary ls;
      ok = SolveLevel(*problem, level, &states, &rho, &ls, &sigma);
      if (level == levels - 1) summary.initial_cost = ls.initial_cost;
      if (level == 0 || !ok) {
        summary.initial_cost = ls.initial_cost;  // the finest level's, comparable
        summary.final_cost = ls.final_cost;
        summary.points = ls.points;
        summary.photometric_residuals = ls.photometric_residuals;
        summary.depth_residuals = ls.depth_residuals;
        summary.message = ls.message;
      }
      summary.iterations += ls.iterations;
      ok = ok && ls.usable;
    }
    summary.usable = ok;
    if (summary.usable) {
      for (size_t i = 0; i < n; ++i) {
        frames[i].world_from_cam = FromBlock(states[i].data());
        frames[i].a = std::exp(states[i][7]);
        frames[i].b = states[i][8];
        auto& pts = frames[i].data->points;
        for (size_t k = 0; k < pts.size(); ++k) pts[k].rho = rho.at(i, k);
      }
    }
    if (problem->marginalize_front && o_.marginalize) {
      // At the solved values (or the given ones when the solve was not usable).
      std::vector<FrameState> at = StatesOf(frames);
      problem->prior = Marginalize(*problem, &at, sigma);
      summary.marginalized = true;
    } else if (problem->marginalize_front) {
      problem->prior = MarginalPrior();
    }
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
  }

 private:
  // Whether point p of host h, at the states given, is seen in target t (inside the image
  // with a margin at `level`, in front, and not occluded by the target's depth).
  bool Visible(const RefineProblem& problem, const std::vector<FrameState>& s, size_t h, size_t t,
               double u0, double v0, double rho, int level) const {
    const PinholeCamera& cam = problem.camera;
    const Eigen::Vector3d ray((u0 - cam.cx) / cam.fx, (v0 - cam.cy) / cam.fy, 1.0);
    const Eigen::Vector3d x = HostToTarget(s[h].data(), s[t].data(), Eigen::Vector3d(ray / rho));
    if (x.z() < 0.1) return false;
    const double pu = cam.fx * x.x() / x.z() + cam.cx, pv = cam.fy * x.y() / x.z() + cam.cy;
    const double margin = 4.0 * (1 << level);
    if (pu < margin || pv < margin || pu > cam.width - 1 - margin || pv > cam.height - 1 - margin) {
      return false;
    }
    return !(o_.occlusion_threshold > 0 &&
             HiddenIn(problem.frames[t].data->depth_m, pu, pv, x.z(), o_.occlusion_threshold));
  }

  // The residuals of one point of host h (photometric and depth to every other keyframe that
  // sees it, its inverse-depth prior), added to `pb` and appended to `terms`.
  // With `deltas`, the frame blocks are their increments (delta_frame.h): the photometric
  // residual is a DeltaPhotometricCost, the depth residual wrapped in a DeltaCost; without,
  // the ambient blocks of `s` (under FrameManifold).
  void AddPoint(const RefineProblem& problem, size_t h, size_t k, int level,
                std::vector<FrameState>* s, const Deltas* delta_frames, InverseDepths* rho,
                const DepthMaps* depths, const ceres::LossFunction* huber, ceres::Problem* pb,
                std::vector<Term>* terms, RefineSummary* summary) const {
    std::vector<DeltaFrame>* deltas = delta_frames != nullptr ? delta_frames->frames : nullptr;
    const size_t n = problem.frames.size();
    const KeyframeData& kf = *problem.frames[h].data;
    const DirectPoint& p = kf.points[k];
    double* r = &rho->at(h, k);
    const PinholeCamera& cam = kf.pyramid[static_cast<size_t>(level)].camera;
    const double u = AtLevel(p.u, level), v = AtLevel(p.v, level);
    const std::array<double, 8> host = PatternAtLevel(kf, p, level);
    bool any = false;
    for (size_t t = 0; t < problem.frames.size(); ++t) {
      if (t == h || !Visible(problem, *s, h, t, p.u, p.v, *r, level)) continue;
      const cv::Mat* image = &problem.frames[t].data->pyramid[static_cast<size_t>(level)].igg;
      ceres::CostFunction* cost = nullptr;
      if (deltas != nullptr) {
        cost = new DeltaPhotometricCost(
            image, cam, u, v, host, &(*deltas)[h], &(*deltas)[t],
            delta_frames->pairs != nullptr ? &(*delta_frames->pairs)[h * n + t] : nullptr);
      } else {
        cost = new PhotometricCost(image, cam, u, v, host);
      }
      std::vector<double*> params{Block(h, s, deltas), Block(t, s, deltas), r};
      pb->AddResidualBlock(cost, const_cast<ceres::LossFunction*>(huber), params);
      terms->push_back({cost, huber, params});
      ++summary->photometric_residuals;
      any = true;
      if (o_.depth_weight > 0) {
        ceres::CostFunction* depth = Framed(
            new TangentCost(new ceres::AutoDiffCostFunction<DepthConsistencyCost, 1, 9, 9, 1>(
                                new DepthConsistencyCost(depths->maps[t].get(), problem.camera, p.u,
                                                         p.v, o_.depth_weight)),
                            {true, true, false}),
            {h, t, kNotAFrame}, deltas);
        pb->AddResidualBlock(depth, nullptr, params);
        terms->push_back({depth, nullptr, params});
        ++summary->depth_residuals;
      }
    }
    if (!any) return;
    ++summary->points;
    if (o_.optimize_depth) {
      auto* prior = new ScalarPrior(p.rho_prior, o_.depth_prior_weight / p.sigma_rho);
      pb->AddResidualBlock(prior, nullptr, r);
      terms->push_back({prior, nullptr, {r}});
    } else {
      pb->SetParameterBlockConstant(r);
    }
  }

  bool SolveLevel(const RefineProblem& problem, int level, std::vector<FrameState>* states_io,
                  InverseDepths* rho_io, RefineSummary* summary_out, double* sigma_out) const {
    RefineSummary& summary = *summary_out;
    const auto& frames = problem.frames;
    const size_t n = frames.size();
    std::vector<FrameState> s = *states_io;  // the states Visible() tests at: delta = 0
    InverseDepths rho = *rho_io;
    const auto depths = o_.depth_weight > 0 ? std::make_unique<DepthMaps>(frames) : nullptr;
    NormalisedHuber huber(o_.huber);                // outlives the problem
    std::vector<DeltaFrame> d(s.begin(), s.end());  // each keyframe about its state now
    DeltaCallback callback(&d);
    // Each (host, target) pair's motion once per evaluation point (one thread evaluates).
    std::vector<RelativeCache> pairs;
    if (o_.threads <= 1) {
      pairs.reserve(n * n);
      for (size_t h = 0; h < n; ++h) {
        for (size_t t = 0; t < n; ++t) pairs.emplace_back(&d[h], &d[t]);
      }
    }
    const auto problem_ptr = NewDeltaProblem(&d, &callback);
    ceres::Problem& pb = *problem_ptr;
    std::vector<Term> terms;
    const Deltas deltas{&d, pairs.empty() ? nullptr : &pairs};
    for (size_t h = 0; h < n; ++h) {
      for (size_t k = 0; k < rho.size(h); ++k) {
        AddPoint(problem, h, k, level, &s, &deltas, &rho, depths.get(), &huber, &pb, &terms,
                 &summary);
      }
    }
    int priors = 0;
    for (size_t i = 1; i < n; ++i) {
      if (!frames[i].has_prior) continue;
      pb.AddResidualBlock(Framed(RelativePrior(frames[i].prior_prev_from_this), {i - 1, i}, &d),
                          nullptr, Blocks({i - 1, i}, &s, &d));
      ++priors;
    }
    if (!problem.prior.empty()) {
      const std::vector<size_t> pf = PriorFrames(problem);
      pb.AddResidualBlock(Framed(new MarginalPriorCost(problem.prior), pf, &d), nullptr,
                          Blocks(pf, &s, &d));
      ++priors;
    } else {
      // The gauge: the oldest keyframe's pose and exposure stay as they are.
      pb.SetParameterBlockConstant(d[0].delta.data());
    }
    // Photometric noise: given, or robust (1.4826 MAD about 0) from the initial residuals.
    double sigma = o_.photometric_sigma;
    if (sigma <= 0) {
      std::vector<double> abs_r;
      for (const auto& t : terms) {
        if (t.loss != &huber) continue;
        double r[8];
        t.cost->Evaluate(t.params.data(), r, nullptr);
        for (double v : r) abs_r.push_back(std::abs(v));
      }
      if (!abs_r.empty()) {
        auto mid = abs_r.begin() + static_cast<std::ptrdiff_t>(abs_r.size() / 2);
        std::nth_element(abs_r.begin(), mid, abs_r.end());
        sigma = std::max(1.4826 * *mid, 0.5);
      } else {
        sigma = 1;
      }
    }
    huber.set_sigma(sigma);
    if (summary.photometric_residuals == 0 && priors == 0) {
      summary.message = "no point of the window is seen by another keyframe";
      return false;
    }
    ceres::Solver::Options options;
    options.max_num_iterations = o_.max_iterations;
    options.num_threads = o_.threads;
    options.minimizer_progress_to_stdout = false;
    options.logging_type = ceres::SILENT;
    // Levenberg-Marquardt damps with diag(J^T J) either way; Jacobi scaling of the columns
    // gives the same steps (up to its +1 and the damping's clamps: the bench's solution agrees
    // to 0.1 um) and costs a pass over the Jacobian every evaluation (5 % of the solve).
    options.jacobi_scaling = false;
    callback.SkipUnusedJacobians(&options);  // the last iteration's Jacobian goes unused
    if (o_.optimize_depth && summary.points > 0) {
      // Inverse depths first: the Schur complement eliminates them (one scalar per point).
      auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      for (auto& v : rho.values) {
        if (pb.HasParameterBlock(&v)) ordering->AddElementToGroup(&v, 0);
      }
      for (auto& f : d) ordering->AddElementToGroup(f.delta.data(), 1);
      options.linear_solver_type = ceres::DENSE_SCHUR;
      options.linear_solver_ordering = ordering;
    } else {
      options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    }
    ceres::Solver::Summary cs;
    ceres::Solve(options, &pb, &cs);
    summary.initial_cost = cs.initial_cost;
    summary.final_cost = cs.final_cost;
    summary.iterations = static_cast<int>(cs.iterations.size());
    summary.usable =
        cs.IsSolutionUsable() && std::isfinite(cs.final_cost) && cs.final_cost <= cs.initial_cost;
    summary.message = cs.BriefReport();
    *sigma_out = sigma;
    for (size_t i = 0; i < n; ++i) {
      d[i].Update();  // at the solution (the last evaluation may have been a rejected step)
      s[i] = d[i].x;
    }
    if (summary.usable) {
      *states_io = s;
      *rho_io = rho;
    }
    return true;
  }

  ceres::CostFunction* RelativePrior(const Pose& prev_from_this) const {
    return new TangentCost(
        new ceres::AutoDiffCostFunction<RelativePosePrior, 6, 9, 9>(new RelativePosePrior(
            prev_from_this, o_.prior_rotation_deg * M_PI / 180.0, o_.prior_translation_m)),
        {true, true});
  }

  // The window's keyframes the marginalisation prior is over, in its order.
  static std::vector<size_t> PriorFrames(const RefineProblem& problem) {
    std::vector<size_t> out;
    for (size_t id : problem.prior.frames) {
      size_t i = 0;
      while (i < problem.frames.size() && problem.frames[i].id != id) ++i;
      DEVO_CHECK(i < problem.frames.size(),
                 "the marginalisation prior names a keyframe that is "
                 "not in the window");
      out.push_back(i);
    }
    return out;
  }

  // The prior that frames[0] and its points leave on frames[1..] (at the states `s`): the
  // residuals of its points (photometric, depth, inverse-depth priors), the relative-pose
  // prior into frames[1] and the previous prior, linearised, with frames[0]'s states and its
  // points' inverse depths eliminated by the Schur complement (frames[0] is conditioned on,
  // not eliminated, where it is the gauge: no prior yet). Residuals of other keyframes' points
  // seen in frames[0] are dropped, as DSO does, to keep the prior off their inverse depths.
  MarginalPrior Marginalize(const RefineProblem& problem, std::vector<FrameState>* s,
                            double sigma) const {
    const auto& frames = problem.frames;
    const size_t n = frames.size();
    const bool front_free = !problem.prior.empty();
    InverseDepths rho;  // the front's points only
    for (const auto& p : frames[0].data->points) rho.values.push_back(p.rho);
    rho.offset.assign(n + 1, rho.values.size());
    rho.offset[0] = 0;
    // Variable layout: [front (8) if free][front points' rho if free][frames 1..n-1 (8 each)].
    const int front_dim = front_free ? kFrameStateDim : 0;
    const int np = o_.optimize_depth ? static_cast<int>(rho.size(0)) : 0;
    const int m = front_dim + np;
    const int dim = m + kFrameStateDim * static_cast<int>(n - 1);
    std::map<const double*, int> column;  // block -> offset
    if (front_free) column[(*s)[0].data()] = 0;
    for (int k = 0; k < np; ++k) column[&rho.at(0, static_cast<size_t>(k))] = front_dim + k;
    for (size_t i = 1; i < n; ++i) {
      column[(*s)[i].data()] = m + kFrameStateDim * static_cast<int>(i - 1);
    }
    NormalisedHuber huber(o_.huber);
    huber.set_sigma(sigma);
    FrameManifold manifold;
    const auto problem_ptr = NewProblem(s, &manifold);  // owns the cost functions of the terms
    ceres::Problem& pb = *problem_ptr;
    const auto depths = o_.depth_weight > 0 ? std::make_unique<DepthMaps>(frames) : nullptr;
    std::vector<Term> terms;
    RefineSummary unused;
    for (size_t k = 0; k < rho.size(0); ++k) {
      AddPoint(problem, 0, k, 0, s, nullptr, &rho, depths.get(), &huber, &pb, &terms, &unused);
    }
    if (frames[1].has_prior) {
      std::vector<double*> params{(*s)[0].data(), (*s)[1].data()};
      ceres::CostFunction* c = RelativePrior(frames[1].prior_prev_from_this);
      pb.AddResidualBlock(c, nullptr, params);
      terms.push_back({c, nullptr, params});
    }
    if (!problem.prior.empty()) {
      std::vector<double*> params = Blocks(PriorFrames(problem), s, nullptr);
      ceres::CostFunction* c = new MarginalPriorCost(problem.prior);
      pb.AddResidualBlock(c, nullptr, params);
      terms.push_back({c, nullptr, params});
    }
    Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    for (const auto& t : terms) Accumulate(t, column, pb, &hessian, &g);
    MarginalPrior out;
    for (size_t i = 1; i < n; ++i) {
      out.frames.push_back(frames[i].id);
      out.x0.push_back((*s)[i]);
    }
    // The front's points couple only to frames: eliminated one by one, then its frame.
    MarginalizeLinear(hessian, g, m, front_dim, &out.jacobian, &out.r0);
    return out;
  }

  // Adds a term's J^T J and J^T r (robustified: residual and Jacobian scaled by sqrt(rho'),
  // the iteratively-reweighted form) at the columns of its blocks; constant blocks (absent
  // from `column`) are conditioned on. Each block's tangent Jacobian is its ambient one times
  // its manifold's PlusJacobian in `pb` (the identity without one).
  static void Accumulate(const Term& t, const std::map<const double*, int>& column,
                         const ceres::Problem& pb, Eigen::MatrixXd* hessian, Eigen::VectorXd* g) {
    const int rows = t.cost->num_residuals();
    const auto& sizes = t.cost->parameter_block_sizes();
    std::vector<std::vector<double>> jac(sizes.size());
    std::vector<double*> jp(sizes.size());
    for (size_t b = 0; b < sizes.size(); ++b) {
      jac[b].assign(static_cast<size_t>(rows) * static_cast<size_t>(sizes[b]), 0.0);
      jp[b] = jac[b].data();
    }
    Eigen::VectorXd r(rows);
    if (!t.cost->Evaluate(t.params.data(), r.data(), jp.data())) return;
    double w = 1.0;
    if (t.loss != nullptr) {
      double rho[3];
      t.loss->Evaluate(r.squaredNorm(), rho);
      w = std::sqrt(std::max(rho[1], 0.0));
    }
    r *= w;
    std::vector<std::pair<int, Eigen::MatrixXd>> blocks;  // (column, rows x tangent)
    for (size_t b = 0; b < sizes.size(); ++b) {
      const auto it = column.find(t.params[b]);
      if (it == column.end()) continue;
      using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      const ceres::Manifold* manifold = pb.GetManifold(t.params[b]);
      if (manifold == nullptr) {
        blocks.emplace_back(it->second, w * Eigen::Map<const Rows>(jac[b].data(), rows, sizes[b]));
        continue;
      }
      Rows tangent(rows, manifold->TangentSize());
      manifold->RightMultiplyByPlusJacobian(t.params[b], rows, jac[b].data(), tangent.data());
      blocks.emplace_back(it->second, w * tangent);
    }
    for (const auto& [ca, ja] : blocks) {
      g->segment(ca, ja.cols()) += ja.transpose() * r;
      for (const auto& [cb, jb] : blocks) {
        hessian->block(ca, cb, ja.cols(), jb.cols()) += ja.transpose() * jb;
      }
    }
  }

  RefineOptions o_;
};

}  // namespace

std::unique_ptr<WindowRefiner> MakeCeresRefiner(const RefineOptions& options) {
  return std::make_unique<CeresRefiner>(options);
}

}  // namespace devo
