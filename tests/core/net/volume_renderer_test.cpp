#include "core/net/volume_renderer.h"

#include <gtest/gtest.h>

#include <cmath>

namespace devo::net {
namespace {

torch::Tensor Planes3() { return torch::tensor({{2.0, 5.0, 10.0}}, torch::kFloat64); }

RenderOptions Paper() {
  RenderOptions o;
  o.normalize_weights = false;  // eqn 2 exactly
  o.last_interval_m = 1e3;
  return o;
}

TEST(VolumeRenderer, OneOpaquePlaneGivesItsDepth) {
  const auto ones = torch::ones({1, 1, 1, 1}, torch::kFloat64);
  for (int64_t k = 0; k < 3; ++k) {
    torch::Tensor sigma = torch::zeros({1, 3, 1, 1}, torch::kFloat64);
    sigma[0][k] = 1e4;
    const RenderOutput r = RenderDepth(sigma, Planes3(), ones, Paper());
    EXPECT_NEAR(r.depth.item<double>(), Planes3()[0][k].item<double>(), 1e-9);
    EXPECT_NEAR(r.weights[0][k].item<double>(), 1.0, 1e-12);
    EXPECT_NEAR(r.uncertainty.item<double>(), 0.0, 1e-5);
  }
}

TEST(VolumeRenderer, TwoPlanesGiveTheAnalyticExpectation) {
  // sigma 0.2 on plane 0 (interval 3 m * ray factor 1.5 = 4.5 m), 0.05 on plane 1 (5 m * 1.5).
  const double f = 1.5;
  torch::Tensor sigma = torch::tensor({0.2, 0.05, 0.0}, torch::kFloat64).view({1, 3, 1, 1});
  const auto rays = torch::full({1, 1, 1, 1}, f, torch::kFloat64);
  const RenderOutput r = RenderDepth(sigma, Planes3(), rays, Paper());
  const double a0 = 1.0 - std::exp(-0.2 * 3.0 * f);
  const double a1 = 1.0 - std::exp(-0.05 * 5.0 * f);
  const double w0 = a0, w1 = (1.0 - a0) * a1;
  EXPECT_NEAR(r.weights[0][0].item<double>(), w0, 1e-12);
  EXPECT_NEAR(r.weights[0][1].item<double>(), w1, 1e-12);
  EXPECT_NEAR(r.weights[0][2].item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(r.depth.item<double>(), w0 * 2.0 + w1 * 5.0, 1e-12);
  RenderOptions n = Paper();
  n.normalize_weights = true;
  const RenderOutput rn = RenderDepth(sigma, Planes3(), rays, n);
  EXPECT_NEAR(rn.depth.item<double>(), (w0 * 2.0 + w1 * 5.0) / (w0 + w1 + 1e-5), 1e-9);
  const double mean = (w0 * 2.0 + w1 * 5.0) / (w0 + w1);
  const double var = (w0 * std::pow(2.0 - mean, 2) + w1 * std::pow(5.0 - mean, 2)) / (w0 + w1);
  EXPECT_NEAR(r.uncertainty.item<double>(), std::sqrt(var), 1e-9);
}

TEST(VolumeRenderer, WeightsSumToAtMostOne) {
  torch::manual_seed(3);
  const torch::Tensor sigma = torch::rand({2, 16, 4, 5}, torch::kFloat64) * 3.0;
  const Planes p = MakePlanes(2, {16, 0.1, 80.0}, true);
  const RenderOutput r =
      RenderDepth(sigma, p.depth.to(torch::kFloat64),
                  RayLengthFactors(50, 50, 2, 1.5, 4, 5).to(torch::kFloat64), Paper());
  const torch::Tensor s = r.weights.sum(1);
  EXPECT_LE(s.max().item<double>(), 1.0 + 1e-12);
  EXPECT_GE(r.weights.min().item<double>(), 0.0);
  EXPECT_GE(r.depth.min().item<double>(), 0.0);
  EXPECT_LE(r.depth.max().item<double>(), 80.0);
}

TEST(VolumeRenderer, GradientsMatchFiniteDifferences) {
  torch::manual_seed(5);
  const torch::Tensor base = torch::rand({1, 6, 2, 3}, torch::kFloat64) * 0.5;
  const torch::Tensor planes = torch::tensor({{1.0, 2.0, 4.0, 7.0, 12.0, 20.0}}, torch::kFloat64);
  const torch::Tensor rays = RayLengthFactors(3, 3, 1, 0.5, 2, 3).to(torch::kFloat64);
  const torch::Tensor pix = torch::arange(6, torch::kFloat64).view({1, 1, 2, 3}) + 1.0;
  for (const bool normalise : {false, true}) {
    RenderOptions o = Paper();
    o.normalize_weights = normalise;
    // A scalar of depth and uncertainty with distinct pixel weights.
    auto objective = [&](const torch::Tensor& s) {
      const RenderOutput r = RenderDepth(s, planes, rays, o);
      return (r.depth * pix).sum() + 0.3 * (r.uncertainty * pix).sum();
    };
    torch::Tensor sigma = base.clone().requires_grad_(true);
    objective(sigma).backward();
    const torch::Tensor& analytic = sigma.grad();
    const double h = 1e-6;
    for (int64_t i = 0; i < base.numel(); ++i) {
      torch::Tensor plus = base.clone(), minus = base.clone();
      plus.view(-1)[i] += h;
      minus.view(-1)[i] -= h;
      const double numeric =
          (objective(plus).item<double>() - objective(minus).item<double>()) / (2 * h);
      EXPECT_NEAR(analytic.view(-1)[i].item<double>(), numeric, 1e-5 * (1.0 + std::fabs(numeric)))
          << i;
    }
  }
}

TEST(RayLengthFactors, HandWorked) {
  const torch::Tensor r = RayLengthFactors(100.0, 50.0, 1.0, 2.0, 4, 3);
  EXPECT_NEAR(r[0][0][2][1].item<float>(), 1.0f, 1e-7);  // the principal point
  EXPECT_NEAR(r[0][0][0][0].item<float>(), std::sqrt(0.01 * 0.01 + 0.04 * 0.04 + 1.0), 1e-6);
}

TEST(Planes, BinCentresAndStratifiedSamplesInInverseDepth) {
  const PlaneOptions o{8, 0.5, 40.0};
  const Planes c = MakePlanes(1, o, false);
  const double near = 2.0, far = 1.0 / 40.0, w = (near - far) / 8;
  for (int64_t k = 0; k < 8; ++k) {
    EXPECT_NEAR(1.0 / c.depth[0][k].item<double>(), near - (k + 0.5) * w, 1e-5);
    if (k > 0) {
      EXPECT_GT(c.depth[0][k].item<float>(), c.depth[0][k - 1].item<float>());
    }
  }
  const Planes r = MakePlanes(64, o, true);
  const torch::Tensor q = 1.0 / r.depth.to(torch::kFloat64);  // disparity
  for (int64_t k = 0; k < 8; ++k) {
    EXPECT_LE(q.select(1, k).max().item<double>(), near - k * w + 1e-5);
    EXPECT_GE(q.select(1, k).min().item<double>(), near - (k + 1) * w - 1e-5);
  }
  EXPECT_GE(r.disparity.min().item<float>(), 0.0f);
  EXPECT_LE(r.disparity.max().item<float>(), 1.0f);
  EXPECT_FALSE(torch::equal(MakePlanes(1, o, true).depth, MakePlanes(1, o, true).depth));
}

}  // namespace
}  // namespace devo::net
