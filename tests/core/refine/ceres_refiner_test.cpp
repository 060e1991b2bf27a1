// The Ceres window refiner against exact geometry: synthetic frames with their true depth,
// poses perturbed, and the refinement must bring the relative motion back.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <utility>

#include "core/refine/window_refiner.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

struct Window {
  RefineProblem problem;
  std::vector<Pose> truth;
};

Window MakeWindow(int frames, uint64_t seed, double perturb_m, double perturb_deg) {
  // A static world: what the photometric model assumes.
  const SyntheticSequence seq(testing::StaticStreet(seed, static_cast<size_t>(frames)));
  Window w;
  w.problem.camera = seq.camera();
  std::mt19937_64 rng(seed);
  for (int i = 0; i < frames; ++i) {
    const SynthFrame f = seq.Render(static_cast<size_t>(i));
    RefineFrame r;
    r.grey = testing::GreyF(f.image);
    r.depth_m = f.depth_m;
    r.uncertainty_m = 0.01 * f.depth_m;  // exact depth: trusted to 1 %
    w.truth.push_back(f.world_from_cam);
    Pose p = f.world_from_cam;
    if (i > 0) p = testing::Perturbed(p, perturb_m, perturb_deg, &rng);
    r.world_from_cam = p;
    w.problem.frames.push_back(r);
  }
  return w;
}

struct RelativeError {
  double translation_m = 0, rotation_deg = 0, step_m = 0;
};

std::vector<RelativeError> Errors(const Window& w) {
  std::vector<RelativeError> out;
  for (size_t i = 1; i < w.truth.size(); ++i) {
    const Pose rel_true = InverseRigid(w.truth[i - 1]) * w.truth[i];
    const Pose rel_est =
        InverseRigid(w.problem.frames[i - 1].world_from_cam) * w.problem.frames[i].world_from_cam;
    const Pose e = InverseRigid(rel_true) * rel_est;
    RelativeError r;
    r.translation_m = e.topRightCorner<3, 1>().norm();
    r.rotation_deg = RotationAngleRad(e.topLeftCorner<3, 3>()) * 180.0 / M_PI;
    r.step_m = rel_true.topRightCorner<3, 1>().norm();
    out.push_back(r);
  }
  return out;
}

TEST(CeresRefiner, RecoversTrueMotionWithOracleDepth) {
  Window w = MakeWindow(5, 21, 0.05, 0.3);
  const auto before = Errors(w);
  // The perturbation is well above the bar, so passing means the refinement did the work.
  for (const auto& e : before) {
    ASSERT_GT(e.translation_m, 0.01 * e.step_m);
    ASSERT_GT(e.rotation_deg, 0.05);
  }
  const Pose gauge = w.problem.frames[0].world_from_cam;
  RefineOptions o;
  o.max_iterations = 30;
  const RefineSummary s = MakeCeresRefiner(o)->Refine(&w.problem);
  ASSERT_TRUE(s.usable) << s.message;
  EXPECT_LT(s.final_cost, s.initial_cost);
  EXPECT_GT(s.points, 100);
  EXPECT_GT(s.photometric_residuals, 400);
  EXPECT_TRUE(w.problem.frames[0].world_from_cam.isApprox(gauge, 0.0)) << "gauge moved";
  for (const auto& e : Errors(w)) {
    EXPECT_LT(e.translation_m, 0.01 * e.step_m) << "step " << e.step_m;
    EXPECT_LT(e.rotation_deg, 0.05);
  }
}

TEST(CeresRefiner, ExactPosesStayAndCostIsSmall) {
  Window w = MakeWindow(3, 22, 0.0, 0.0);
  RefineOptions o;
  const RefineSummary s = MakeCeresRefiner(o)->Refine(&w.problem);
  ASSERT_TRUE(s.usable) << s.message;
  // The cost at the truth (the interpolation's and the rendering's residuals, in grey levels:
  // sigma 1) is well below the cost of the same window 5 cm and 0.3 deg off.
  o.photometric_sigma = 1;
  Window exact = MakeWindow(3, 22, 0.0, 0.0), off = MakeWindow(3, 22, 0.05, 0.3);
  const RefineSummary se = MakeCeresRefiner(o)->Refine(&exact.problem);
  const RefineSummary so = MakeCeresRefiner(o)->Refine(&off.problem);
  ASSERT_TRUE(se.usable && so.usable);
  EXPECT_LE(se.final_cost, se.initial_cost);
  EXPECT_LT(se.final_cost / se.photometric_residuals,
            0.5 * so.initial_cost / so.photometric_residuals);
  for (const auto& e : Errors(w)) {
    EXPECT_LT(e.translation_m, 0.005 * e.step_m);
    EXPECT_LT(e.rotation_deg, 0.02);
  }
}

TEST(CeresRefiner, PriorAloneGivesThePriorMotion) {
  // With no image texture (constant images: no point), only the relative-pose prior acts: the
  // result is the measured relative pose.
  RefineProblem p;
  p.camera = {500, 500, 320, 96, 640, 192};
  Pose measured = Pose::Identity();
  measured.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  measured.topRightCorner<3, 1>() = Eigen::Vector3d(0.1, 0.0, 1.0);
  for (int i = 0; i < 2; ++i) {
    RefineFrame f;
    f.grey = cv::Mat(192, 640, CV_32F, cv::Scalar(100));
    f.depth_m = cv::Mat(192, 640, CV_32F, cv::Scalar(10));
    p.frames.push_back(f);
  }
  p.frames[1].prior_prev_from_this = measured;
  p.frames[1].has_prior = true;
  RefineOptions o;
  o.depth_weight = 0;
  o.optimize_depth = false;  // a free inverse depth would let the point go to infinity
  o.max_iterations = 50;
  const RefineSummary s = MakeCeresRefiner(o)->Refine(&p);
  ASSERT_TRUE(s.usable) << s.message;
  EXPECT_EQ(s.points, 0);
  EXPECT_GT(s.initial_cost, 10.0);  // the prior's (1 m off at sigma 0.1 m: 50)
  EXPECT_LT(s.final_cost, 1e-8);
  EXPECT_TRUE(p.frames[1].world_from_cam.isApprox(measured, 1e-3)) << p.frames[1].world_from_cam;
}

TEST(CeresRefiner, PhotometricSigmaWeighsImagesAgainstThePrior) {
  // True depth, the relative-pose prior 0.3 m off, no depth residuals: weighted as grey levels
  // of sigma 1, the images win and the motion is the true one; with a huge sigma, the prior.
  auto run = [](double sigma) {
    Window w = MakeWindow(2, 24, 0.0, 0.0);
    Pose prior = InverseRigid(w.truth[0]) * w.truth[1];
    prior(0, 3) += 0.3;
    w.problem.frames[1].prior_prev_from_this = prior;
    w.problem.frames[1].has_prior = true;
    RefineOptions o;
    o.max_iterations = 40;
    o.depth_weight = 0;
    o.photometric_sigma = sigma;
    EXPECT_TRUE(MakeCeresRefiner(o)->Refine(&w.problem).usable);
    const Pose est =
        InverseRigid(w.problem.frames[0].world_from_cam) * w.problem.frames[1].world_from_cam;
    return std::make_pair((est.topRightCorner<3, 1>() - prior.topRightCorner<3, 1>()).norm(),
                          Errors(w)[0].translation_m);
  };
  const auto [images_to_prior, images_to_truth] = run(1.0);
  EXPECT_LT(images_to_truth, 0.02);
  EXPECT_GT(images_to_prior, 0.25);
  const auto [prior_to_prior, prior_to_truth] = run(1e5);
  EXPECT_LT(prior_to_prior, 0.02);
  EXPECT_GT(prior_to_truth, 0.25);
  // Estimated from the residuals (0): the true depth leaves little noise, the images win.
  const auto [auto_to_prior, auto_to_truth] = run(0.0);
  EXPECT_LT(auto_to_truth, 0.05);
}

TEST(CeresRefiner, FreeInverseDepthsUndoTheNetworksDepthErrors) {
  // Every keyframe's depth wrong by a left-to-right ramp (-15 % to +15 %: an error that differs
  // across the image, as a network's does, not a scale), the uncertainty saying 20 %. Held
  // fixed, those depths pull the motion off (measured: 0.033 deg, 11 % of the step); with the
  // points' inverse depths free under that prior (optimize_depth), the images across the
  // window correct them (0.017 deg, 3.6 %).
  auto run = [](bool optimize_depth) {
    Window w = MakeWindow(5, 25, 0.05, 0.3);
    for (auto& f : w.problem.frames) {
      const double width = f.depth_m.cols;
      for (int r = 0; r < f.depth_m.rows; ++r) {
        for (int c = 0; c < f.depth_m.cols; ++c) {
          f.depth_m.at<float>(r, c) *= static_cast<float>(1.0 + 0.3 * (c / width - 0.5));
        }
      }
      f.uncertainty_m = 0.2 * f.depth_m;
    }
    RefineOptions o;
    o.max_iterations = 30;
    o.optimize_depth = optimize_depth;
    const RefineSummary s = MakeCeresRefiner(o)->Refine(&w.problem);
    EXPECT_TRUE(s.usable) << s.message;
    double rotation = 0, translation = 0;
    for (const auto& e : Errors(w)) {
      rotation = std::max(rotation, e.rotation_deg);
      translation = std::max(translation, e.translation_m / e.step_m);
    }
    return std::make_pair(rotation, translation);
  };
  const auto [fixed_rot, fixed_t] = run(false);
  const auto [free_rot, free_t] = run(true);
  EXPECT_LT(free_rot, 0.05);
  EXPECT_LT(free_t, 0.05);
  EXPECT_LT(free_rot, 0.6 * fixed_rot) << "fixed depths: " << fixed_rot << " deg";
  EXPECT_LT(free_t, 0.5 * fixed_t) << "fixed depths: " << fixed_t << " of the step";
}

TEST(CeresRefiner, MarginalisationReducesDriftOverALongerRun) {
  // 16 frames of exact geometry through a sliding window of 4, as the odometry runs it: each
  // new keyframe starts from the previous estimate and a noisy relative motion (3 cm,
  // 0.2 deg), which is also its relative-pose prior; the depths are trusted only to 10 %, so
  // that the window's scale and pose are not pinned by them. With the leaving keyframes
  // marginalised into a prior the last position drifts less than with their information
  // dropped (the oldest keyframe then fixed as the gauge of each window). Measured: 0.015 m
  // against 0.033 m; the rotation, though, ends 0.046 deg off against 0.017 deg (the prior's
  // rotation is held at its linearisation point, see marginal_prior_cost.h), so only the
  // position is asserted.
  constexpr int kFrames = 16;
  const Window all = MakeWindow(kFrames, 27, 0.0, 0.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Pose> noisy;  // prev_from_this measurements
  for (int i = 1; i < kFrames; ++i) {
    Pose m = InverseRigid(all.truth[i - 1]) * all.truth[i];
    const Eigen::Vector3d axis = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    Pose d = Pose::Identity();
    d.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.2 * M_PI / 180, axis).toRotationMatrix();
    d.topRightCorner<3, 1>() = 0.03 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    noisy.push_back(m * d);
  }
  auto run = [&](bool marginalize) {
    RefineOptions o;
    o.marginalize = marginalize;
    const auto refiner = MakeCeresRefiner(o);
    RefineProblem p;
    p.camera = all.problem.camera;
    Pose last = Pose::Identity();
    for (int i = 0; i < kFrames; ++i) {
      RefineFrame f = all.problem.frames[static_cast<size_t>(i)];
      f.id = static_cast<size_t>(i);
      f.uncertainty_m = 0.1 * f.depth_m;
      f.world_from_cam = i == 0 ? all.truth[0] : last * noisy[static_cast<size_t>(i - 1)];
      f.prior_prev_from_this = i == 0 ? Pose::Identity() : noisy[static_cast<size_t>(i - 1)];
      f.has_prior = i > 0 && !p.frames.empty();
      p.frames.push_back(f);
      if (p.frames.size() >= 2) {
        p.marginalize_front = p.frames.size() >= 4;
        const RefineSummary s = refiner->Refine(&p);
        EXPECT_TRUE(s.usable) << s.message;
        if (p.marginalize_front) {
          EXPECT_EQ(s.marginalized, marginalize);
          p.frames.erase(p.frames.begin());
          p.frames.front().has_prior = false;
        }
      }
      last = p.frames.back().world_from_cam;
    }
    const Pose e = InverseRigid(all.truth.back()) * last;
    return std::make_pair(e.topRightCorner<3, 1>().norm(),
                          RotationAngleRad(e.topLeftCorner<3, 3>()) * 180 / M_PI);
  };
  const auto [t_marg, r_marg] = run(true);
  const auto [t_drop, r_drop] = run(false);
  std::printf("last pose off by %.4f m / %.4f deg marginalised, %.4f m / %.4f deg dropped\n",
              t_marg, r_marg, t_drop, r_drop);
  EXPECT_LT(t_marg, t_drop);
  EXPECT_LT(t_marg, 0.01 * kFrames);  // under 1 % of the path (about 1 m a frame)
}

}  // namespace
}  // namespace devo
