#include "core/train/losses.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_tensors.h"

namespace devo::train {
namespace {

// SSIM dissimilarity by hand: explicit loops over a reflection-padded 3x3 window.
double HandSsim(const torch::Tensor& x, const torch::Tensor& y, int64_t r, int64_t c) {
  const int64_t h = x.size(2), w = x.size(3);
  auto reflect = [](int64_t i, int64_t n) { return i < 0 ? -i : (i >= n ? 2 * n - 2 - i : i); };
  double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -1; dc <= 1; ++dc) {
      const double a = x[0][0][reflect(r + dr, h)][reflect(c + dc, w)].item<double>();
      const double b = y[0][0][reflect(r + dr, h)][reflect(c + dc, w)].item<double>();
      mx += a / 9, my += b / 9, sxx += a * a / 9, syy += b * b / 9, sxy += a * b / 9;
    }
  }
  const double c1 = 1e-4, c2 = 9e-4;
  const double ssim = ((2 * mx * my + c1) * (2 * (sxy - mx * my) + c2)) /
                      ((mx * mx + my * my + c1) * (sxx - mx * mx + syy - my * my + c2));
  return std::clamp((1 - ssim) / 2, 0.0, 1.0);
}

TEST(Ssim, MatchesAHandComputation) {
  torch::manual_seed(1);
  const torch::Tensor x = torch::rand({1, 1, 5, 6}, torch::kFloat64);
  const torch::Tensor y = (x * 0.7 + 0.2 * torch::rand({1, 1, 5, 6}, torch::kFloat64)).clamp(0, 1);
  const torch::Tensor s = SsimDissimilarity(x, y);
  for (int64_t r = 0; r < 5; ++r) {
    for (int64_t c = 0; c < 6; ++c)
      EXPECT_NEAR(s[0][0][r][c].item<double>(), HandSsim(x, y, r, c), 1e-12);
  }
}

TEST(Photometric, ZeroForIdenticalImagesPositiveOtherwise) {
  torch::manual_seed(2);
  const torch::Tensor x = torch::rand({2, 3, 8, 9});
  EXPECT_LT(PhotometricError(x, x).abs().max().item<float>(), 1e-6f);
  EXPECT_GT(PhotometricError(x, torch::rand({2, 3, 8, 9})).mean().item<float>(), 0.1f);
}

using testing::FromImage;
using testing::FromPose;
using testing::Intrinsics;

TEST(Photometric, WarpWithTrueDepthAndPoseIsLowAndRisesWhenPerturbed) {
  SynthOptions o;
  o.frames = 8;
  o.seed = 5;
  o.width = 320;
  o.height = 96;
  o.supersample = 2;
  o.brightness_changes = false;
  const SyntheticSequence seq(o);
  const SynthFrame t = seq.Render(5), s = seq.Render(6);
  const torch::Tensor depth =
      torch::from_blob(t.depth_m.data, {1, 1, 96, 320}, torch::kFloat32).clone();
  const torch::Tensor static_mask =
      (depth > 0) & (torch::from_blob(t.moving.data, {1, 1, 96, 320}, torch::kUInt8) == 0);
  const torch::Tensor k = Intrinsics(seq.camera());
  auto loss_with = [&](const Pose& source_from_target) {
    const Projection p = ProjectIntoSource(depth.clamp_min(0.1), k, FromPose(source_from_target));
    const torch::Tensor warped = Sample(FromImage(s.image), p.grid);
    const torch::Tensor e = PhotometricError(warped, FromImage(t.image));
    const torch::Tensor m = static_mask.to(torch::kFloat32) * p.valid;
    return (e * m).sum().item<double>() / m.sum().item<double>();
  };
  const Pose truth = InverseRigid(s.world_from_cam) * t.world_from_cam;
  Pose perturbed = truth;
  perturbed(0, 3) += 0.05 * truth.topRightCorner<3, 1>().norm();
  const double low = loss_with(truth), high = loss_with(perturbed);
  const double identity =
      PhotometricError(FromImage(s.image), FromImage(t.image)).mean().item<double>();
  EXPECT_LT(low, 0.06);
  EXPECT_GT(high, 1.3 * low) << low << " " << high;
  EXPECT_GT(identity, 1.5 * low);
}

TEST(AutoMask, HidesAStaticCameraPair) {
  torch::manual_seed(3);
  const torch::Tensor target = torch::rand({1, 3, 16, 20});
  // The camera did not move: the source equals the target; a wrong warp scrambles it.
  const torch::Tensor source = target.clone();
  const torch::Tensor scrambled = target.roll(3, 3);
  torch::Tensor mask;
  MinReprojectionLoss({PhotometricError(scrambled, target)}, {PhotometricError(source, target)},
                      true, &mask);
  EXPECT_LT(mask.mean().item<float>(), 0.01f);  // the identity wins almost everywhere
  torch::Tensor no_mask;
  const torch::Tensor l =
      MinReprojectionLoss({PhotometricError(scrambled, target)}, {}, false, &no_mask);
  EXPECT_EQ(no_mask.mean().item<float>(), 1.0f);
  EXPECT_GT(l.item<float>(), 0.05f);
}

// The edge-aware smoothness by hand (monodepth2's get_smooth_loss): the disparity divided by
// its mean, |first differences| weighted by exp(-mean over channels of the image's |differences|),
// each direction's mean, summed.
double HandSmoothness(const torch::Tensor& disp, const torch::Tensor& image) {
  const int64_t h = disp.size(2), w = disp.size(3), channels = image.size(1);
  double mean = 0;
  for (int64_t r = 0; r < h; ++r)
    for (int64_t c = 0; c < w; ++c) mean += disp[0][0][r][c].item<double>() / double(h * w);
  mean += 1e-7;  // the loss's guard against a zero mean
  auto d = [&](int64_t r, int64_t c) { return disp[0][0][r][c].item<double>() / mean; };
  auto edge = [&](int64_t r0, int64_t c0, int64_t r1, int64_t c1) {
    double g = 0;
    for (int64_t k = 0; k < channels; ++k)
      g += std::abs(image[0][k][r0][c0].item<double>() - image[0][k][r1][c1].item<double>());
    return std::exp(-g / double(channels));
  };
  double gx = 0, gy = 0;
  for (int64_t r = 0; r < h; ++r)
    for (int64_t c = 0; c + 1 < w; ++c)
      gx += std::abs(d(r, c) - d(r, c + 1)) * edge(r, c, r, c + 1) / double(h * (w - 1));
  for (int64_t r = 0; r + 1 < h; ++r)
    for (int64_t c = 0; c < w; ++c)
      gy += std::abs(d(r, c) - d(r + 1, c)) * edge(r, c, r + 1, c) / double((h - 1) * w);
  return gx + gy;
}

TEST(Smoothness, EqualsTheHandComputedEdgeAwareSum) {
  torch::manual_seed(4);
  const torch::Tensor image = torch::rand({1, 3, 5, 7}, torch::kFloat64);
  const torch::Tensor disp = torch::rand({1, 1, 5, 7}, torch::kFloat64) + 0.1;
  EXPECT_NEAR(SmoothnessLoss(disp, image).item<double>(), HandSmoothness(disp, image), 1e-12);
  // Scale-free (to the guard's 1e-7): the disparity is divided by its mean.
  EXPECT_NEAR(SmoothnessLoss(disp * 7.0, image).item<double>(), HandSmoothness(disp * 7.0, image),
              1e-12);
  EXPECT_NEAR(SmoothnessLoss(disp * 7.0, image).item<double>(), HandSmoothness(disp, image), 1e-6);
  EXPECT_NEAR(SmoothnessLoss(torch::full({1, 1, 5, 7}, 0.3), image).item<float>(), 0.0f, 1e-7f);
}

TEST(Smoothness, ADisparityEdgeOnAnImageEdgeCostsLess) {
  // A disparity step between columns 3 and 4 (a near object against the far background).
  torch::Tensor disp = torch::full({1, 1, 6, 8}, 0.2, torch::kFloat64);
  disp.narrow(3, 4, 4).fill_(0.6);
  const torch::Tensor flat = torch::full({1, 3, 6, 8}, 0.5, torch::kFloat64);
  torch::Tensor edge_there = flat.clone(), edge_elsewhere = flat.clone();
  edge_there.narrow(3, 4, 4).fill_(0.9);      // the image's edge where the depth's is
  edge_elsewhere.narrow(3, 2, 6).fill_(0.9);  // the same edge two columns off
  const double on_flat = SmoothnessLoss(disp, flat).item<double>();
  const double on_edge = SmoothnessLoss(disp, edge_there).item<double>();
  const double off_edge = SmoothnessLoss(disp, edge_elsewhere).item<double>();
  // Only the 6 step differences count; an image step of 0.4 weighs them by exp(-0.4).
  EXPECT_NEAR(on_edge / on_flat, std::exp(-0.4), 1e-12);
  EXPECT_NEAR(off_edge, on_flat, 1e-12);
  // Gradients are finite and flatten the step: a descent step raises the low side (column 3)
  // and lowers the high side (column 4).
  torch::Tensor d = disp.clone().requires_grad_(true);
  SmoothnessLoss(d, flat).backward();
  EXPECT_TRUE(torch::isfinite(d.grad()).all().item<bool>());
  EXPECT_LT(d.grad()[0][0][0][3].item<double>(), 0.0);
  EXPECT_GT(d.grad()[0][0][0][4].item<double>(), 0.0);
}

TEST(Regularisers, BrightnessAndOcclusionMask) {
  EXPECT_NEAR(
      BrightnessRegulariser(torch::tensor({1.0, 1.2}), torch::tensor({0.0, -0.1})).item<float>(),
      (0.04 + 0.01) / 2, 1e-6);
  const torch::Tensor m =
      OcclusionMask(torch::tensor({10.0, 10.0, 10.0}), torch::tensor({10.5, 13.0, 7.0}), 0.1);
  EXPECT_EQ(m[0].item<float>(), 1.0f);  // 0.5 / 20.5 < 0.1
  EXPECT_EQ(m[1].item<float>(), 0.0f);  // 3 / 23 > 0.1: occluded
  EXPECT_EQ(m[2].item<float>(), 0.0f);
}

}  // namespace
}  // namespace devo::train
