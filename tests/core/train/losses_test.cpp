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

TEST(Smoothness, ZeroForConstantDisparityAndFiniteGradients) {
  torch::manual_seed(4);
  const torch::Tensor image = torch::rand({1, 3, 12, 14});
  EXPECT_NEAR(SmoothnessLoss(torch::full({1, 1, 12, 14}, 0.3), image).item<float>(), 0.0f, 1e-7f);
  torch::Tensor disp = (torch::rand({1, 1, 12, 14}) + 0.1).requires_grad_(true);
  const torch::Tensor l = SmoothnessLoss(disp, image);
  l.backward();
  EXPECT_GT(l.item<float>(), 0.0f);
  EXPECT_TRUE(torch::isfinite(disp.grad()).all().item<bool>());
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
