// The inference-only fused ops against the plain LibTorch ops they replace.
#include "core/net/inference_ops.h"

#include <gtest/gtest.h>

#include "core/net/checkpoint.h"
#include "core/net/devnet.h"
#include "core/net/render_kernel.h"
#include "tests/support/temp_dir.h"

namespace devo::net {
namespace {

constexpr auto kNhwc = torch::MemoryFormat::ChannelsLast;

TEST(InferenceOps, FusedPathOnlyWithoutAutogradOnChannelsLastFloats) {
  const torch::Tensor x = torch::rand({1, 4, 6, 8}).contiguous(kNhwc);
  {
    torch::NoGradGuard no_grad;
    EXPECT_TRUE(FusedInferencePath(x));
    EXPECT_FALSE(FusedInferencePath(torch::rand({1, 4, 6, 8})));  // NCHW
    EXPECT_FALSE(FusedInferencePath(x.to(torch::kFloat64)));
  }
  EXPECT_FALSE(FusedInferencePath(x));  // autograd on: the plain ops (differentiable)
}

TEST(InferenceOps, ReflectPadEqualsLibTorchExactly) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(4);
  for (const auto& shape : std::vector<std::vector<int64_t>>{{2, 5, 7, 9}, {1, 16, 2, 3}}) {
    const torch::Tensor x = torch::randn(shape).contiguous(kNhwc);
    const torch::Tensor fused = ReflectPad1(x);
    EXPECT_TRUE(fused.is_contiguous(kNhwc));
    EXPECT_TRUE(torch::equal(fused, torch::reflection_pad2d(x, {1, 1, 1, 1})));
  }
}

TEST(InferenceOps, UpsampleConcatPadEqualsTheThreeOpsExactly) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({2, 3, 4, 5}).contiguous(kNhwc);
  const torch::Tensor skip = torch::randn({2, 7, 8, 10}).contiguous(kNhwc);
  const torch::Tensor plain = torch::reflection_pad2d(
      torch::cat({torch::upsample_nearest2d(x, {8, 10}), skip}, 1), {1, 1, 1, 1});
  const torch::Tensor fused = UpsampleConcatReflectPad(x, skip);
  EXPECT_EQ(fused.sizes(), plain.sizes());
  EXPECT_TRUE(torch::equal(fused, plain));
  // Without a skip input (the decoder's last level).
  EXPECT_TRUE(
      torch::equal(UpsampleConcatReflectPad(x, torch::Tensor()),
                   torch::reflection_pad2d(torch::upsample_nearest2d(x, {8, 10}), {1, 1, 1, 1})));
  // A mismatched skip is refused.
  EXPECT_THROW(UpsampleConcatReflectPad(x, torch::randn({2, 7, 8, 9}).contiguous(kNhwc)),
               c10::Error);
}

TEST(InferenceOps, MaxPoolEqualsLibTorchExactly) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  // Odd and even sizes, the smallest input, and the first shape again (its kept primitive).
  for (const auto& shape : std::vector<std::vector<int64_t>>{
           {2, 5, 7, 9}, {1, 64, 8, 10}, {1, 3, 2, 2}, {1, 16, 3, 5}, {2, 5, 7, 9}}) {
    const torch::Tensor x = torch::randn(shape).contiguous(kNhwc);
    const torch::Tensor fused = MaxPool3x3Stride2(x);
    EXPECT_TRUE(fused.is_contiguous(kNhwc));
    EXPECT_TRUE(torch::equal(fused, torch::max_pool2d(x, 3, 2, 1)));
  }
  // NCHW or autograd: LibTorch's pooling.
  const torch::Tensor nchw = torch::randn({1, 4, 6, 6});
  EXPECT_TRUE(torch::equal(MaxPool3x3Stride2(nchw), torch::max_pool2d(nchw, 3, 2, 1)));
}

TEST(InferenceOps, OnePassRenderingEqualsTheRenderer) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(6);
  const int64_t k = 24, h = 12, w = 20;
  const Planes planes = MakePlanes(2, {k, 0.1, 100.0}, true);
  // Densities from empty space to opaque, so that weights pile up anywhere along the ray.
  const torch::Tensor sigma = torch::exp(torch::randn({2, k, h, w}) * 3.0 - 2.0);
  const torch::Tensor ray = RayLengthFactors(15.0, 14.0, 9.5, 5.5, h, w);
  for (const bool normalise : {true, false}) {
    RenderOptions o;
    o.normalize_weights = normalise;
    // The reference in double precision; the float renderer beside it for scale.
    const RenderOutput ref = RenderDepth(
        sigma.to(torch::kFloat64), planes.depth.to(torch::kFloat64), ray.to(torch::kFloat64), o);
    const RenderOutput plain = RenderDepth(sigma, planes.depth, ray, o);
    const double plain_err = (plain.depth - ref.depth).abs().max().item<double>();
    for (const auto layout : {kNhwc, torch::MemoryFormat::Contiguous}) {
      const RenderOutput got = RenderDepthInference(sigma.contiguous(layout), planes.depth, ray, o);
      EXPECT_FALSE(got.weights.defined());
      const double err = (got.depth.to(torch::kFloat64) - ref.depth).abs().max().item<double>();
      const double unc_err =
          (got.uncertainty.to(torch::kFloat64) - ref.uncertainty).abs().max().item<double>();
      std::printf("max |depth error| one-pass %.3g, float renderer %.3g; uncertainty %.3g\n", err,
                  plain_err, unc_err);
      EXPECT_LT(err, 1e-4);              // metres, depths up to 100
      EXPECT_LE(err, plain_err + 1e-6);  // no worse than the float renderer
      EXPECT_LT(unc_err, 1e-4);
    }
  }
  // One opaque plane: its depth exactly, no spread.
  torch::Tensor opaque = torch::zeros({1, k, 1, 1});
  opaque[0][5] = 1e6;
  const Planes mid = MakePlanes(1, {k, 0.1, 100.0}, false);
  const RenderOutput one = RenderDepthInference(opaque, mid.depth, torch::ones({1, 1, 1, 1}), {});
  EXPECT_NEAR(one.depth.item<double>(), mid.depth[0][5].item<double>() / (1.0 + 1e-5), 1e-6);
  EXPECT_LT(one.uncertainty.item<double>(), 1e-5);
}

// The per-pixel loop's two forms (AVX2 and scalar) against each other and against the
// differentiable renderer in double precision, for plane counts on and off the vector loop's
// multiple of eight, and pixel counts on and off its block of sixteen.
TEST(InferenceOps, VectorAndScalarRenderLoopsAgreeWithTheDoubleRenderer) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(8);
  if (!detail::Avx2Available()) GTEST_SKIP() << "no AVX2 in this build or CPU: scalar loop only";
  for (const int64_t k : {8, 12, 24, 32}) {
    for (const int64_t count : {1, 15, 16, 37, 250}) {
      const Planes planes = MakePlanes(1, {k, 0.1, 100.0}, true);
      const torch::Tensor sigma = torch::exp(torch::randn({1, k, 1, count}) * 3.0 - 2.0);
      const torch::Tensor ray = 1.0 + 0.3 * torch::rand({1, 1, 1, count});
      const torch::Tensor z = planes.depth.to(torch::kFloat64).contiguous();
      const torch::Tensor gap = torch::cat({z.narrow(1, 1, k - 1) - z.narrow(1, 0, k - 1),
                                            torch::full({1, 1}, 1e3, z.options())},
                                           1)
                                    .to(torch::kFloat32)
                                    .contiguous();
      const torch::Tensor sigma_nhwc = sigma.contiguous(kNhwc);
      for (const bool normalise : {true, false}) {
        RenderOptions o;
        o.normalize_weights = normalise;
        const RenderOutput ref =
            RenderDepth(sigma.to(torch::kFloat64), z, ray.to(torch::kFloat64), o);
        torch::Tensor depth[2], unc[2];
        for (int form = 0; form < 2; ++form) {
          depth[form] = torch::full({count}, -1.0f);
          unc[form] = torch::full({count}, -1.0f);
          detail::RenderPixelsArgs args;
          args.sigma = sigma_nhwc.data_ptr<float>();
          args.gap = gap.data_ptr<float>();
          args.depth_m = z.data_ptr<double>();
          args.ray = ray.data_ptr<float>();
          args.planes = k;
          args.count = count;
          args.normalise = normalise;
          args.depth_out = depth[form].data_ptr<float>();
          args.uncertainty_out = unc[form].data_ptr<float>();
          (form == 0 ? detail::RenderPixelsAvx2 : detail::RenderPixelsScalar)(args);
        }
        const torch::Tensor ref_depth = ref.depth.flatten();
        const torch::Tensor ref_unc = ref.uncertainty.flatten();
        SCOPED_TRACE(::testing::Message()
                     << "K " << k << ", " << count << " pixels, normalise " << normalise);
        for (int form = 0; form < 2; ++form) {
          EXPECT_LT((depth[form].to(torch::kFloat64) - ref_depth).abs().max().item<double>(), 1e-4);
          EXPECT_LT((unc[form].to(torch::kFloat64) - ref_unc).abs().max().item<double>(), 1e-4);
        }
        // The two forms differ only by rounding (float results, a few ulp of 100 m).
        EXPECT_LT((depth[0] - depth[1]).abs().max().item<double>(), 2e-5);
        EXPECT_LT((unc[0] - unc[1]).abs().max().item<double>(), 2e-5);
      }
    }
  }
}

TEST(InferenceOps, ChannelsLastInferenceGivesThePlainPathsDepth) {
  torch::manual_seed(7);
  DevNetConfig c;
  c.planes = 8;
  c.height = 64;
  c.width = 128;
  DevNet model(c);
  model->eval();
  const torch::Tensor images = torch::rand({1, 3, 64, 128});
  const Planes planes = MakePlanes(1, c.plane_options(), false);
  torch::NoGradGuard no_grad;
  const DepthOutputs plain = model->PredictDepth(images, planes, 74, 123, 63.5, 31.5, false);
  ASSERT_TRUE(plain.render[0].weights.defined());  // NCHW: the plain renderer
  ToChannelsLast(*model);
  const DepthOutputs fused =
      model->PredictDepth(images.contiguous(kNhwc), planes, 74, 123, 63.5, 31.5, false);
  EXPECT_FALSE(fused.render[0].weights.defined());  // the one-pass renderer ran
  ASSERT_EQ(fused.sigma.size(), 1u);                // only the scale-0 head
  EXPECT_TRUE(torch::allclose(fused.sigma[0], plain.sigma[0], 1e-4, 1e-5));
  // The depth is the fused densities rendered in double precision (the same rays); against the
  // plain path's depth it differs only as much as the densities' rounding moves a depth
  // rendered from an untrained net's near-empty volume (~1e-3 relative).
  const RenderOutput ref =
      RenderDepth(fused.sigma[0].to(torch::kFloat64), planes.depth.to(torch::kFloat64),
                  RayLengthFactors(74, 123, 63.5, 31.5, 64, 128).to(torch::kFloat64), c.render);
  const torch::Tensor rel =
      (fused.render[0].depth.to(torch::kFloat64) - ref.depth).abs() / ref.depth;
  EXPECT_LT(rel.max().item<double>(), 1e-4);
  EXPECT_TRUE(torch::allclose(fused.render[0].uncertainty.to(torch::kFloat64), ref.uncertainty,
                              1e-3, 1e-3));
  EXPECT_TRUE(torch::allclose(fused.render[0].depth, plain.render[0].depth, 1e-2, 1e-3));
}

}  // namespace
}  // namespace devo::net

namespace devo::net {
namespace {

// BatchNorm statistics and affine parameters away from their initial values, so that folding
// them has something to fold.
void RandomiseBatchNorms(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (auto& item : m.named_buffers()) {
    const std::string& name = item.key();
    torch::Tensor& t = item.value();
    if (name.find("running_mean") != std::string::npos) t.normal_(0.0, 0.5);
    if (name.find("running_var") != std::string::npos) t.uniform_(0.3, 2.0);
  }
  for (auto& item : m.named_parameters()) {
    const std::string& name = item.key();
    torch::Tensor& t = item.value();
    if (name.find("bn") == std::string::npos && name.find("downsample.1") == std::string::npos)
      continue;
    if (name.find("weight") != std::string::npos) t.uniform_(0.5, 1.5);
    if (name.find("bias") != std::string::npos) t.normal_(0.0, 0.3);
  }
}

TEST(FoldBatchNorm, FoldedEncodersGiveTheSameFeaturesAndPose) {
  torch::manual_seed(8);
  for (const int layers : {18, 50}) {
    DevNetConfig c;
    c.planes = 8;
    c.height = 64;
    c.width = 128;
    c.depth_layers = layers;
    DevNet model(c);
    RandomiseBatchNorms(*model);
    model->eval();
    torch::NoGradGuard no_grad;
    const torch::Tensor images = torch::rand({2, 3, 64, 128});
    const torch::Tensor pair = torch::rand({2, 6, 64, 128});
    const auto before = model->depth_encoder->forward(images);
    const PoseOutput pose_before = model->PredictPose(pair);
    model->FoldBatchNorm();
    EXPECT_TRUE(model->folded());
    const auto after = model->depth_encoder->forward(images);
    ASSERT_EQ(after.size(), before.size());
    for (size_t i = 0; i < after.size(); ++i) {
      const double scale = before[i].abs().max().item<double>();
      EXPECT_LT((after[i] - before[i]).abs().max().item<double>(), 1e-5 * scale + 1e-6)
          << "ResNet-" << layers << " feature " << i;
    }
    const PoseOutput pose_after = model->PredictPose(pair);
    EXPECT_TRUE(torch::allclose(pose_after.axis_angle, pose_before.axis_angle, 1e-4, 1e-6));
    EXPECT_TRUE(torch::allclose(pose_after.translation, pose_before.translation, 1e-4, 1e-6));
    // Folded and channels-last: the packed convolutions (oneDNN, ReLU and residual fused).
    ToChannelsLast(*model);
    const auto packed = model->depth_encoder->forward(images.contiguous(kNhwc));
    for (size_t i = 0; i < packed.size(); ++i) {
      EXPECT_TRUE(packed[i].is_contiguous(kNhwc));
      const double scale = before[i].abs().max().item<double>();
      EXPECT_LT((packed[i] - before[i]).abs().max().item<double>(), 1e-5 * scale + 1e-6)
          << "ResNet-" << layers << " packed feature " << i;
    }
    const PoseOutput pose_packed = model->PredictPose(pair.contiguous(kNhwc));
    EXPECT_TRUE(torch::allclose(pose_packed.axis_angle, pose_before.axis_angle, 1e-4, 1e-6));
    EXPECT_TRUE(torch::allclose(pose_packed.translation, pose_before.translation, 1e-4, 1e-6));
    // A folded model's weights are not its checkpoint's: saving it is refused.
    devo::testing::TempDir dir;
    EXPECT_THROW(SaveModel(dir / "m", model, SpecFromConfig(c)), c10::Error);
  }
}

}  // namespace
}  // namespace devo::net
