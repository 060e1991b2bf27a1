#include "core/train/losses.h"

namespace devo::train {
namespace F = torch::nn::functional;

torch::Tensor SsimDissimilarity(const torch::Tensor& x_in, const torch::Tensor& y_in) {
  const torch::Tensor x = torch::reflection_pad2d(x_in, {1, 1, 1, 1});
  const torch::Tensor y = torch::reflection_pad2d(y_in, {1, 1, 1, 1});
  auto pool = [](const torch::Tensor& t) { return torch::avg_pool2d(t, 3, 1); };
  const torch::Tensor mu_x = pool(x), mu_y = pool(y);
  const torch::Tensor sigma_x = pool(x * x) - mu_x * mu_x;
  const torch::Tensor sigma_y = pool(y * y) - mu_y * mu_y;
  const torch::Tensor sigma_xy = pool(x * y) - mu_x * mu_y;
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  const torch::Tensor n = (2 * mu_x * mu_y + c1) * (2 * sigma_xy + c2);
  const torch::Tensor d = (mu_x * mu_x + mu_y * mu_y + c1) * (sigma_x + sigma_y + c2);
  return torch::clamp((1 - n / d) / 2, 0, 1);
}

torch::Tensor PhotometricError(const torch::Tensor& x, const torch::Tensor& y, double ssim_weight) {
  const torch::Tensor l1 = (x - y).abs().mean(1, true);
  const torch::Tensor ssim = SsimDissimilarity(x, y).mean(1, true);
  return ssim_weight * ssim + (1.0 - ssim_weight) * l1;
}

Projection ProjectIntoSource(const torch::Tensor& depth, const torch::Tensor& k,
                             const torch::Tensor& source_from_target) {
  const int64_t b = depth.size(0), h = depth.size(2), w = depth.size(3);
  const auto opts = depth.options();
  const torch::Tensor u = torch::arange(w, opts).view({1, 1, w}).expand({1, h, w});
  const torch::Tensor v = torch::arange(h, opts).view({1, h, 1}).expand({1, h, w});
  const torch::Tensor pix =
      torch::stack({u, v, torch::ones_like(u)}, 1).view({1, 3, h * w}).expand({b, 3, h * w});
  const torch::Tensor rays = torch::bmm(torch::inverse(k), pix);  // [B, 3, N]
  const torch::Tensor points = rays * depth.view({b, 1, h * w});  // target frame
  const torch::Tensor r = source_from_target.narrow(1, 0, 3).narrow(2, 0, 3);
  const torch::Tensor t = source_from_target.narrow(1, 0, 3).narrow(2, 3, 1);
  const torch::Tensor p_src = torch::bmm(r, points) + t;  // source frame
  const torch::Tensor z = p_src.narrow(1, 2, 1);
  const torch::Tensor cam = torch::bmm(k, p_src);
  const torch::Tensor px = cam.narrow(1, 0, 1) / (z + 1e-7), py = cam.narrow(1, 1, 1) / (z + 1e-7);
  Projection out;
  out.depth = z.view({b, 1, h, w});
  const torch::Tensor gx = px / (w - 1) * 2 - 1, gy = py / (h - 1) * 2 - 1;
  out.grid = torch::cat({gx, gy}, 1).view({b, 2, h, w}).permute({0, 2, 3, 1});
  out.valid = ((z > 1e-3) & (px >= 0) & (px <= w - 1) & (py >= 0) & (py <= h - 1))
                  .to(depth.dtype())
                  .view({b, 1, h, w});
  return out;
}

torch::Tensor Sample(const torch::Tensor& source, const torch::Tensor& grid) {
  return F::grid_sample(source, grid,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kBorder)
                            .align_corners(true));
}

torch::Tensor MinReprojectionLoss(const std::vector<torch::Tensor>& reprojection,
                                  const std::vector<torch::Tensor>& identity, bool automask,
                                  torch::Tensor* mask_out) {
  TORCH_CHECK(!reprojection.empty(), "at least one source frame");
  std::vector<torch::Tensor> all;
  if (automask) {
    TORCH_CHECK(identity.size() == reprojection.size(), "one identity error per source");
    // Ties are broken towards the identity, as Monodepth2 does with a jitter of 1e-5 scale;
    // a fixed offset keeps it deterministic.
    for (const auto& e : identity) all.push_back(e + 1e-5);
  }
  for (const auto& e : reprojection) all.push_back(e);
  const torch::Tensor stacked = torch::cat(all, 1);
  const auto [minimum, index] = stacked.min(1, true);
  if (mask_out != nullptr) {
    *mask_out = (index >= static_cast<int64_t>(automask ? identity.size() : 0)).to(stacked.dtype());
  }
  return minimum.mean();
}

torch::Tensor SmoothnessLoss(const torch::Tensor& disparity, const torch::Tensor& image) {
  const torch::Tensor d = disparity / (disparity.mean({2, 3}, true) + 1e-7);
  auto dx = [](const torch::Tensor& t) {
    return t.narrow(3, 0, t.size(3) - 1) - t.narrow(3, 1, t.size(3) - 1);
  };
  auto dy = [](const torch::Tensor& t) {
    return t.narrow(2, 0, t.size(2) - 1) - t.narrow(2, 1, t.size(2) - 1);
  };
  const torch::Tensor gx = dx(d).abs() * torch::exp(-dx(image).abs().mean(1, true));
  const torch::Tensor gy = dy(d).abs() * torch::exp(-dy(image).abs().mean(1, true));
  return gx.mean() + gy.mean();
}

torch::Tensor BrightnessRegulariser(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - 1).pow(2) + b.pow(2)).mean();
}

torch::Tensor OcclusionMask(const torch::Tensor& z_t, const torch::Tensor& z_s, double gamma) {
  return ((z_t - z_s).abs() / (z_t + z_s + 1e-7) < gamma).to(z_t.dtype());
}

}  // namespace devo::train
