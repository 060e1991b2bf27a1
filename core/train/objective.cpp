#include "core/train/objective.h"

#include "core/train/losses.h"

namespace devo::train {
namespace F = torch::nn::functional;

torch::Tensor ScaleIntrinsics(const torch::Tensor& k, int scale) {
  const double f = 1.0 / static_cast<double>(1 << scale);
  torch::Tensor out = k.clone();
  out.select(1, 0).select(1, 0).mul_(f);
  out.select(1, 1).select(1, 1).mul_(f);
  out.select(1, 0).select(1, 2).add_(0.5).mul_(f).sub_(0.5);
  out.select(1, 1).select(1, 2).add_(0.5).mul_(f).sub_(0.5);
  return out;
}

PairMotion PredictPairMotion(net::DevNet& model, const torch::Tensor& colour_aug) {
  const torch::Tensor target = colour_aug.select(1, 0);
  const torch::Tensor prev = colour_aug.select(1, 1);
  const torch::Tensor next = colour_aug.select(1, 2);
  const int64_t b = target.size(0);
  const torch::Tensor pairs =
      torch::cat({torch::cat({prev, target}, 1), torch::cat({target, next}, 1)}, 0);
  const net::PoseOutput p = model->PredictPose(pairs);
  PairMotion m;
  // (prev, target): target_from_prev; its inverse is prev_from_target.
  m.prev_from_target = net::TransformFromParameters(p.axis_angle.narrow(0, 0, b),
                                                    p.translation.narrow(0, 0, b), true);
  // (target, next): next_from_target.
  m.next_from_target = net::TransformFromParameters(p.axis_angle.narrow(0, b, b),
                                                    p.translation.narrow(0, b, b), false);
  m.a_prev = p.a.narrow(0, 0, b);
  m.b_prev = p.b.narrow(0, 0, b);
  m.a_next = p.a.narrow(0, b, b);
  m.b_next = p.b.narrow(0, b, b);
  return m;
}

torch::Tensor RenderFromSourceVolume(const torch::Tensor& sigma_s, const torch::Tensor& plane_depth,
                                     const torch::Tensor& k,
                                     const torch::Tensor& source_from_target,
                                     const net::RenderOptions& render, torch::Tensor* valid_out) {
  const int64_t b = sigma_s.size(0), kp = sigma_s.size(1), h = sigma_s.size(2), w = sigma_s.size(3);
  const auto opts = sigma_s.options();
  // Target rays' plane points: X = z_k K^-1 (u, v, 1), [B, 3, K*h*w].
  const torch::Tensor u = torch::arange(w, opts).view({1, 1, w}).expand({1, h, w});
  const torch::Tensor v = torch::arange(h, opts).view({1, h, 1}).expand({1, h, w});
  const torch::Tensor pix = torch::stack({u, v, torch::ones_like(u)}, 1).view({1, 3, h * w});
  const torch::Tensor rays = torch::matmul(torch::inverse(k), pix);  // [B, 3, hw]
  const torch::Tensor z = plane_depth.view({b, 1, kp, 1});
  const torch::Tensor points = (rays.view({b, 3, 1, h * w}) * z).view({b, 3, kp * h * w});
  const torch::Tensor r = source_from_target.narrow(1, 0, 3).narrow(2, 0, 3);
  const torch::Tensor t = source_from_target.narrow(1, 0, 3).narrow(2, 3, 1);
  const torch::Tensor ps = torch::bmm(r, points) + t;  // [B, 3, N]
  const torch::Tensor zs = ps.select(1, 2);            // [B, N]
  const torch::Tensor cam = torch::bmm(k, ps);
  const torch::Tensor zsafe = torch::clamp_min(zs, 1e-3);
  const torch::Tensor px = cam.select(1, 0) / zsafe, py = cam.select(1, 1) / zsafe;
  // Fractional plane index of the source depth: planes are increasing in depth, so their
  // inverse depths are decreasing; search in the ascending (flipped) inverse depths.
  const torch::Tensor inv_planes = plane_depth.reciprocal().flip({1}).contiguous();  // ascending
  const torch::Tensor inv = zsafe.reciprocal().contiguous();
  torch::Tensor hi = torch::searchsorted(inv_planes, inv).clamp(1, kp - 1);
  const torch::Tensor lo = hi - 1;
  const torch::Tensor a_lo = inv_planes.gather(1, lo), a_hi = inv_planes.gather(1, hi);
  const torch::Tensor frac = (inv - a_lo) / (a_hi - a_lo);
  const torch::Tensor ascending_index = lo.to(opts.dtype()) + frac;
  const torch::Tensor plane_index = static_cast<double>(kp - 1) - ascending_index;
  const torch::Tensor gx = px / static_cast<double>(w - 1) * 2 - 1;
  const torch::Tensor gy = py / static_cast<double>(h - 1) * 2 - 1;
  const torch::Tensor gz = plane_index / static_cast<double>(kp - 1) * 2 - 1;
  // Behind the source camera: push outside the volume (zero density).
  const torch::Tensor behind = zs <= 1e-3;
  const torch::Tensor gxm = torch::where(behind, torch::full_like(gx, 3.0), gx);
  const torch::Tensor grid = torch::stack({gxm, gy, gz}, -1).view({b, kp, h, w, 3});
  const torch::Tensor sampled = F::grid_sample(sigma_s.unsqueeze(1), grid,
                                               F::GridSampleFuncOptions()
                                                   .mode(torch::kBilinear)
                                                   .padding_mode(torch::kZeros)
                                                   .align_corners(true))
                                    .squeeze(1);  // [B, K, h, w]
  // |K^-1 (u, v, 1)| per pixel for this batch's intrinsics.
  const torch::Tensor ray_factor = rays.norm(2, 1).view({b, 1, h, w});
  const net::RenderOutput out = net::RenderDepth(sampled, plane_depth, ray_factor, render);
  if (valid_out != nullptr) {
    *valid_out = (out.weights.sum(1, true) > 0.5).to(opts.dtype());
  }
  return out.depth;
}

namespace {

torch::Tensor Upsample(const torch::Tensor& x, int64_t h, int64_t w) {
  if (x.size(2) == h && x.size(3) == w) return x;
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{h, w})
                               .mode(torch::kBilinear)
                               .align_corners(false));
}

torch::Tensor Downsample(const torch::Tensor& x, int scale) {
  if (scale == 0) return x;
  const int64_t f = int64_t{1} << scale;
  return torch::avg_pool2d(x, f, f);
}

torch::Tensor SampleNearest(const torch::Tensor& source, const torch::Tensor& grid) {
  return F::grid_sample(source, grid,
                        F::GridSampleFuncOptions()
                            .mode(torch::kNearest)
                            .padding_mode(torch::kBorder)
                            .align_corners(true));
}

torch::Tensor Brighten(const torch::Tensor& warped, const torch::Tensor& a, const torch::Tensor& b,
                       bool inverse) {
  const torch::Tensor av = a.view({-1, 1, 1, 1}), bv = b.view({-1, 1, 1, 1});
  return inverse ? (warped - bv) / av : warped * av + bv;
}

}  // namespace

net::Planes TrainingPlanes(const net::DevNetConfig& config, int64_t batch,
                           at::Generator& generator) {
  const bool random = config.decoder != "released";
  return net::MakePlanes(batch, config.plane_options(), random, generator);
}

Predictions Predict(net::DevNet& model, const Batch& batch, const net::Planes& planes,
                    const TrainLossOptions& o) {
  const int64_t b = batch.colour.size(0);
  Predictions pred;
  // Each sample its own intrinsics (a flipped one has its principal point mirrored).
  pred.target = model->PredictDepth(batch.colour_aug.select(1, 0), planes, batch.k, true);
  pred.motion = PredictPairMotion(model, batch.colour_aug);
  if (o.occlusion_mask || o.depth_consistency) {
    torch::NoGradGuard no_grad;
    const torch::Tensor both =
        torch::cat({batch.colour_aug.select(1, 1), batch.colour_aug.select(1, 2)}, 0);
    net::Planes p2{planes.depth.repeat({2, 1}), planes.disparity.repeat({2, 1})};
    const net::DepthOutputs d =
        model->PredictDepth(both, p2, torch::cat({batch.k, batch.k}, 0), true);
    for (int64_t j = 0; j < 2; ++j) {
      net::DepthOutputs& source = pred.sources[static_cast<size_t>(j)];
      for (size_t s = 0; s < d.sigma.size(); ++s) {
        source.sigma.push_back(d.sigma[s].narrow(0, j * b, b));
        net::RenderOutput r;
        r.depth = d.render[s].depth.narrow(0, j * b, b);
        source.render.push_back(r);
      }
    }
  }
  return pred;
}

torch::Tensor DistillationLoss(const torch::Tensor& depth, const torch::Tensor& teacher,
                               int64_t batch_size) {
  TORCH_CHECK(depth.sizes() == teacher.sizes() && depth.dim() == 4 && depth.size(0) <= batch_size &&
                  batch_size > 0,
              "DistillationLoss: depth ", depth.sizes(), ", teacher ", teacher.sizes(), ", batch ",
              batch_size);
  const torch::Tensor per_sample =
      (torch::log(depth) - torch::log(teacher.detach())).abs().mean({1, 2, 3});
  return per_sample.sum() / static_cast<double>(batch_size);
}

LossTerms ComputeLoss(net::DevNet& model, const Batch& batch, const net::Planes& planes,
                      const TrainLossOptions& o, const BatchShard* shard) {
  return ComputeLoss(batch, Predict(model, batch, planes, o), planes, o, model->config().render,
                     shard);
}

LossTerms ComputeLoss(const Batch& batch, const Predictions& pred, const net::Planes& planes,
                      const TrainLossOptions& o, const net::RenderOptions& render,
                      const BatchShard* shard) {
  const torch::Tensor target = batch.colour.select(1, 0);
  const std::array<torch::Tensor, 2> sources{batch.colour.select(1, 1), batch.colour.select(1, 2)};
  const int64_t h = target.size(2), w = target.size(3);
  const auto k0 = batch.k;
  const net::DepthOutputs& depth = pred.target;
  const PairMotion& motion = pred.motion;
  const std::array<net::DepthOutputs, 2>& source_depth = pred.sources;
  const std::array<torch::Tensor, 2> source_from_target{motion.prev_from_target,
                                                        motion.next_from_target};
  const std::array<torch::Tensor, 2> a{motion.a_prev, motion.a_next};
  const std::array<torch::Tensor, 2> bb{motion.b_prev, motion.b_next};

  std::vector<torch::Tensor> identity;
  if (o.automask) {
    for (const auto& s : sources) identity.push_back(PhotometricError(s, target, o.ssim_weight));
  }

  LossTerms terms;
  torch::Tensor total = torch::zeros({}, target.options());
  for (int s = 0; s < o.scales; ++s) {
    const torch::Tensor depth_s = depth.render[static_cast<size_t>(s)].depth;
    const torch::Tensor full = Upsample(depth_s, h, w);
    std::vector<torch::Tensor> reprojection;
    double occlusion_kept = 0;
    for (int j = 0; j < 2; ++j) {
      const Projection proj = ProjectIntoSource(full, k0, source_from_target[j]);
      torch::Tensor warped = Sample(sources[j], proj.grid);
      if (o.brightness) warped = Brighten(warped, a[j], bb[j], j == 0);
      torch::Tensor e = PhotometricError(warped, target, o.ssim_weight);
      if (o.occlusion_mask) {
        const torch::Tensor zs_full =
            Upsample(source_depth[static_cast<size_t>(j)].render[0].depth, h, w);
        const torch::Tensor zs = SampleNearest(zs_full, proj.grid);
        const torch::Tensor keep = OcclusionMask(proj.depth.detach(), zs, o.gamma);
        occlusion_kept += keep.mean().item<double>() / 2;
        // An occluded pixel takes the largest possible error (constant, no gradient), so the
        // other source or the identity wins.
        e = torch::where(keep > 0.5, e, torch::ones_like(e));
      }
      reprojection.push_back(e);
    }
    torch::Tensor mask;
    const torch::Tensor lp = MinReprojectionLoss(reprojection, identity, o.automask, &mask);
    const torch::Tensor disp = depth_s.reciprocal();
    const torch::Tensor ls = SmoothnessLoss(disp, Downsample(target, s));
    torch::Tensor scale_loss = lp + (o.alpha / static_cast<double>(1 << s)) * ls;
    terms.photometric += lp.item<double>() / o.scales;
    terms.smoothness += ls.item<double>() / o.scales;
    if (s == 0) {
      terms.automask_kept = mask.mean().item<double>();
      terms.occlusion_kept = o.occlusion_mask ? occlusion_kept : 1.0;
    }
    if (o.depth_consistency) {
      const torch::Tensor ks = ScaleIntrinsics(k0, s);
      torch::Tensor ld_sum = torch::zeros({}, target.options());
      for (int j = 0; j < 2; ++j) {
        torch::Tensor valid;
        const torch::Tensor z_st = RenderFromSourceVolume(
            source_depth[static_cast<size_t>(j)].sigma[static_cast<size_t>(s)], planes.depth, ks,
            source_from_target[j].detach(), render, &valid);
        torch::Tensor m = valid;
        if (o.occlusion_mask) {
          const Projection ps =
              ProjectIntoSource(depth_s.detach(), ks, source_from_target[j].detach());
          const torch::Tensor zs = SampleNearest(
              source_depth[static_cast<size_t>(j)].render[static_cast<size_t>(s)].depth, ps.grid);
          m = m * OcclusionMask(ps.depth, zs, o.gamma) * ps.valid;
        }
        const torch::Tensor err = (z_st - depth_s).abs() / (z_st + depth_s + 1e-7);
        // (sum over ranks of fraction * this = the global batch's masked mean)
        const torch::Tensor denominator =
            shard != nullptr ? (shard->sum_over_ranks(m.sum().detach()) + 1.0) * shard->fraction
                             : m.sum() + 1.0;
        ld_sum = ld_sum + (err * m).sum() / denominator;
      }
      const torch::Tensor ld = ld_sum / 2;
      terms.depth_consistency += ld.item<double>() / o.scales;
      scale_loss = scale_loss + o.beta * ld;
    }
    total = total + scale_loss / static_cast<double>(o.scales);
  }
  if (o.brightness) {
    const torch::Tensor lr = (BrightnessRegulariser(motion.a_prev, motion.b_prev) +
                              BrightnessRegulariser(motion.a_next, motion.b_next)) /
                             2;
    terms.brightness = lr.item<double>();
    total = total + o.eta * lr;
  }
  terms.total = total;
  return terms;
}

bool GradientsFinite(net::DevNet& model) {
  for (const auto& p : model->parameters()) {
    if (p.grad().defined() && !torch::isfinite(p.grad()).all().item<bool>()) return false;
  }
  return true;
}

}  // namespace devo::train
