#include "core/net/devnet.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/net/checkpoint.h"
#include "core/net/depth_pose_model.h"
#include "tests/support/error_matchers.h"
#include "tests/support/temp_dir.h"

namespace devo::net {
namespace {

DevNetConfig Tiny(int64_t planes = 8) {
  DevNetConfig c;
  c.planes = planes;
  c.height = 64;
  c.width = 128;
  return c;
}

TEST(ResnetEncoder, TorchvisionNamesAndParameterCounts) {
  const ResnetEncoder r18(18, 1), r50(50, 1), pose(18, 2);
  // torchvision resnet18/50 without the fc layer: 11,689,512 - 513,000 and 25,557,032 - 2,049,000.
  EXPECT_EQ(CountParameters(*r18), 11176512);
  EXPECT_EQ(CountParameters(*r50), 23508032);
  EXPECT_EQ(CountParameters(*pose), 11176512 + 64 * 3 * 7 * 7);  // conv1 takes 6 channels
  const auto params = r18->named_parameters();
  const auto buffers = r18->named_buffers();
  for (const char* key :
       {"encoder.conv1.weight", "encoder.bn1.bias", "encoder.layer1.0.conv1.weight",
        "encoder.layer2.0.downsample.0.weight", "encoder.layer4.1.bn2.weight"}) {
    EXPECT_TRUE(params.contains(key)) << key;
  }
  EXPECT_TRUE(buffers.contains("encoder.layer3.1.bn1.running_var"));
  EXPECT_TRUE(r50->named_parameters().contains("encoder.layer4.2.conv3.weight"));
}

TEST(DevNet, OutputShapesAndRangesAtEveryScale) {
  torch::manual_seed(1);
  DevNet model(Tiny());
  model->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor images = torch::rand({2, 3, 64, 128});
  const Planes planes = MakePlanes(2, model->config().plane_options(), false);
  const DepthOutputs out = model->PredictDepth(images, planes, 74.0, 123.0, 63.5, 31.5, true);
  ASSERT_EQ(out.sigma.size(), 4u);
  ASSERT_EQ(out.render.size(), 4u);
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(out.sigma[s].sizes(), (std::vector<int64_t>{2, 8, 64 >> s, 128 >> s}));
    EXPECT_EQ(out.render[s].depth.sizes(), (std::vector<int64_t>{2, 1, 64 >> s, 128 >> s}));
    EXPECT_GE(out.sigma[s].min().item<float>(), 0.0f);
    EXPECT_GE(out.render[s].depth.min().item<float>(),
              0.1f - 1e-4f);  // normalised: within the planes
    EXPECT_LE(out.render[s].depth.max().item<float>(), 100.0f + 1e-3f);
    EXPECT_TRUE(torch::isfinite(out.render[s].uncertainty).all().item<bool>());
  }
  const PoseOutput pose = model->PredictPose(torch::rand({2, 6, 64, 128}));
  EXPECT_EQ(pose.axis_angle.sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(pose.translation.sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_GT(pose.a.min().item<float>(), 0.0f);
  // Deterministic: the same input gives the same output.
  const DepthOutputs again = model->PredictDepth(images, planes, 74.0, 123.0, 63.5, 31.5, false);
  EXPECT_TRUE(torch::equal(again.render[0].depth, out.render[0].depth));
}

// The released decoder written again from the spec's table (devnet-spec.md, section 3) in
// plain functional ops over the module's named parameters: stage n = 0..4 runs on f(4 - n).
std::vector<torch::Tensor> ReleasedByTheTable(const torch::nn::Module& decoder,
                                              const std::vector<torch::Tensor>& f) {
  namespace F = torch::nn::functional;
  const auto p = decoder.named_parameters();
  auto conv3_reflect = [&](const torch::Tensor& x, const std::string& name) {
    return F::conv2d(F::pad(x, F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReflect)),
                     p[name + ".weight"], F::Conv2dFuncOptions().bias(p[name + ".bias"]));
  };
  auto lrelu = [](const torch::Tensor& x) {
    return F::leaky_relu(x, F::LeakyReLUFuncOptions().negative_slope(0.01));
  };
  std::vector<torch::Tensor> sigma(4);
  torch::Tensor x, previous;
  for (int n = 0; n < 5; ++n) {
    const std::string k = std::to_string(n);
    torch::Tensor in = F::conv2d(f[static_cast<size_t>(4 - n)], p["reduce." + k + ".weight"]);
    if (n > 0) in = torch::cat({in, 0.5 * x, 0.1 * previous}, 1);
    x = lrelu(conv3_reflect(in, "iconv." + k + ".conv"));
    // Channel attention: GAP, fc, ReLU, fc, sigmoid, scale; then a zero-padded 3x3 and ReLU.
    const torch::Tensor gap = x.mean({2, 3});
    const torch::Tensor w =
        torch::sigmoid(F::linear(torch::relu(F::linear(gap, p["merge." + k + ".ca.fc.0.weight"])),
                                 p["merge." + k + ".ca.fc.2.weight"]));
    x = torch::relu(
        F::conv2d(x * w.unsqueeze(2).unsqueeze(3), p["merge." + k + ".conv_se.weight"],
                  F::Conv2dFuncOptions().padding(1).bias(p["merge." + k + ".conv_se.bias"])));
    x = F::interpolate(
        lrelu(x),
        F::InterpolateFuncOptions().scale_factor(std::vector<double>{2, 2}).mode(torch::kNearest));
    previous = torch::relu(conv3_reflect(x, "disp." + k + ".0.conv")) + 1e-8;
    if (n > 0) sigma[static_cast<size_t>(4 - n)] = previous;
  }
  return sigma;
}

TEST(DevNet, ReleasedDecoderFollowsTheSpecsTable) {
  torch::manual_seed(3);
  DevNetConfig c = Tiny();
  c.decoder = "released";
  DevNet model(c);
  model->eval();
  torch::NoGradGuard no_grad;
  // Weights away from their initialisation so that no ReLU sits dead everywhere.
  for (auto& q : model->decoder_module().parameters()) q.add_(0.02 * torch::randn_like(q));
  const torch::Tensor images = torch::rand({2, 3, 64, 128});
  const Planes planes = MakePlanes(2, c.plane_options(), false);
  const DepthOutputs out = model->PredictDepth(images, planes, 74, 123, 63.5, 31.5, true);
  const auto expected =
      ReleasedByTheTable(model->decoder_module(), model->depth_encoder->forward(images));
  for (int s = 0; s < 4; ++s) {
    ASSERT_EQ(out.sigma[s].sizes(), expected[s].sizes()) << "scale " << s;
    EXPECT_TRUE(torch::allclose(out.sigma[s], expected[s], 1e-4, 1e-6))
        << "scale " << s << ": max difference "
        << (out.sigma[s] - expected[s]).abs().max().item<float>();
    // Not a dead head: the densities vary over the image.
    EXPECT_GT(out.sigma[s].std().item<float>(), 1e-4f) << "scale " << s;
  }
  // No plane input: other planes give the very same densities.
  const Planes other = MakePlanes(2, c.plane_options(), true);
  const DepthOutputs moved = model->PredictDepth(images, other, 74, 123, 63.5, 31.5, false);
  EXPECT_TRUE(torch::equal(moved.sigma[0], out.sigma[0]));
  EXPECT_TRUE(model->named_parameters().contains("depth_decoder.merge.0.ca.fc.0.weight"));
  EXPECT_TRUE(model->named_parameters().contains("depth_decoder.disp.4.0.conv.weight"));
  // The spec's arithmetic for the released decoder: ~8.20 M parameters for R18 and S = 32.
  ReleasedDecoder r18_s32(std::vector<int64_t>{64, 64, 128, 256, 512}, 32);
  EXPECT_NEAR(CountParameters(*r18_s32) / 1e6, 8.20, 0.1);
  c.decoder = "unet";
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

TEST(DevNet, PlaneEmbeddingConditionsTheDensities) {
  // The paper decoder sees the planes only through their embedding, [q, sin(2^l pi q),
  // cos(2^l pi q)] for l = 0..2 (E = 7, laid out component by component over the K planes),
  // which enters the decoder's stages: other planes change the densities at every scale, a
  // decoder without the embedding does not see them at all.
  torch::manual_seed(2);
  DevNet model(Tiny());
  model->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor images = torch::rand({1, 3, 64, 128});
  const Planes a = MakePlanes(1, model->config().plane_options(), false);
  const Planes b = MakePlanes(1, model->config().plane_options(), true);
  const auto oa = model->PredictDepth(images, a, 74, 123, 63.5, 31.5, true);
  const auto ob = model->PredictDepth(images, b, 74, 123, 63.5, 31.5, true);
  for (int s = 0; s < 4; ++s) {
    const float change = (oa.sigma[s] - ob.sigma[s]).abs().mean().item<float>() /
                         oa.sigma[s].abs().mean().item<float>();
    EXPECT_GT(change, 1e-3f) << "scale " << s << ": the planes barely change the densities";
  }
  const torch::Tensor e = model->depth_decoder->Embed(a.disparity);
  ASSERT_EQ(e.sizes(), (std::vector<int64_t>{1, 56}));  // K * E = 8 * 7
  for (int64_t k = 0; k < 8; ++k) {
    const double q = a.disparity[0][k].item<double>();
    std::vector<double> expected{q};
    for (int l = 0; l < 3; ++l) {
      expected.push_back(std::sin(std::pow(2.0, l) * M_PI * q));
      expected.push_back(std::cos(std::pow(2.0, l) * M_PI * q));
    }
    for (int64_t j = 0; j < 7; ++j)
      EXPECT_NEAR(e[0][j * 8 + k].item<double>(), expected[static_cast<size_t>(j)], 1e-5)
          << "plane " << k << ", component " << j;
  }
  DevNetConfig plain = Tiny();
  plain.embedding_frequencies = 0;
  torch::manual_seed(2);
  DevNet blind(plain);
  blind->eval();
  EXPECT_TRUE(torch::equal(blind->PredictDepth(images, a, 74, 123, 63.5, 31.5, false).sigma[0],
                           blind->PredictDepth(images, b, 74, 123, 63.5, 31.5, false).sigma[0]));
}

TEST(DensityDecoder, FusedEmbeddingEqualsTheConcatenation) {
  torch::manual_seed(9);
  ResnetEncoder encoder(18, 1);
  DecoderOptions fused{8, 3, false, true}, plain{8, 3, false, false};
  DensityDecoder a(encoder->num_ch_enc(), fused), b(encoder->num_ch_enc(), plain);
  torch::NoGradGuard no_grad;
  for (auto& p : b->named_parameters()) p.value().copy_(a->named_parameters()[p.key()]);
  const auto expect_equal = [&](int64_t batch, const char* what) {
    const auto features = encoder->forward(torch::rand({batch, 3, 64, 96}));
    const Planes planes = MakePlanes(batch, {8, 0.1, 100.0}, true);
    const auto sa = a->forward(features, planes.disparity),
               sb = b->forward(features, planes.disparity);
    for (size_t s = 0; s < 4; ++s)
      EXPECT_TRUE(torch::allclose(sa[s], sb[s], 1e-4, 1e-5)) << what << ", scale " << s;
  };
  expect_equal(2, "two images");  // the constant's share added after the convolution
  expect_equal(1, "one image");   // ... and as the convolution's bias
  // Weights changed in place (as an optimiser step or a checkpoint load does): the fused
  // decoder's kept copy of the convolution weights must follow.
  for (auto& p : a->parameters()) p.mul_(1.5).add_(0.01);
  for (auto& p : b->named_parameters()) p.value().copy_(a->named_parameters()[p.key()]);
  expect_equal(1, "after an in-place weight change");
}

TEST(PoseNet, AxisAngleMatchesEigenAndInverts) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 0.7);
  torch::Tensor v = torch::empty({16, 3}, torch::kFloat64),
                t = torch::empty({16, 3}, torch::kFloat64);
  for (int64_t i = 0; i < 16; ++i) {
    for (int64_t j = 0; j < 3; ++j) {
      v[i][j] = n(rng);
      t[i][j] = n(rng);
    }
  }
  const torch::Tensor r = AxisAngleToMatrix(v);
  for (int64_t i = 0; i < 16; ++i) {
    const Eigen::Vector3d e(v[i][0].item<double>(), v[i][1].item<double>(), v[i][2].item<double>());
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(e.norm(), e.normalized()).toRotationMatrix();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(r[i][a][b].item<double>(), expected(a, b), 1e-6);
    }
  }
  const torch::Tensor m = TransformFromParameters(v, t, false),
                      mi = TransformFromParameters(v, t, true);
  // Monodepth2's axis / (theta + 1e-7) leaves R orthonormal to ~1e-7 only.
  EXPECT_TRUE(torch::allclose(torch::bmm(m, mi), torch::eye(4, torch::kFloat64).expand({16, 4, 4}),
                              1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(m.narrow(1, 0, 3).select(2, 3), t));
}

bool SameState(torch::nn::Module& a, torch::nn::Module& b) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  const auto ba = a.named_buffers(), bb = b.named_buffers();
  if (pa.size() != pb.size() || ba.size() != bb.size()) return false;
  for (const auto& p : pa) {
    if (!torch::equal(p.value(), pb[p.key()])) return false;
  }
  for (const auto& p : ba) {
    if (!torch::equal(p.value(), bb[p.key()])) return false;
  }
  return true;
}

TEST(PoseNet, InitialTranslationShiftsTheOutputByExactlyThePrior) {
  torch::manual_seed(4);
  DevNet model(Tiny());
  model->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor pairs = torch::rand({3, 6, 64, 128});
  const PoseOutput before = model->PredictPose(pairs);
  model->pose_decoder->SetInitialTranslation(0.02, -0.01, -0.1);
  const PoseOutput after = model->PredictPose(pairs);
  // The bias enters after the spatial mean, times 0.01: the output moves by the prior itself
  // (the untrained head's bias was zero-mean noise; the new bias replaces it).
  const torch::Tensor shift = after.translation - before.translation;
  EXPECT_TRUE(torch::allclose(after.axis_angle, before.axis_angle));
  EXPECT_TRUE(torch::allclose(after.a, before.a));
  EXPECT_LT((shift - shift[0]).abs().max().item<float>(), 1e-6f) << "the same for every pair";
  EXPECT_LT(after.translation.select(1, 2).max().item<float>(), -0.05f);
  EXPECT_NEAR(after.translation.select(1, 2).mean().item<float>(), -0.1f, 0.03f);
}

TEST(Checkpoint, RoundTripIsBitExact) {
  testing::TempDir dir;
  torch::manual_seed(7);
  DevNet model(Tiny());
  ModelSpec spec;
  spec.step = 1234;
  spec.note = "round trip";
  SaveModel(dir.path(), model, spec);
  ModelSpec loaded_spec;
  DevNet loaded = LoadModel(dir.path(), &loaded_spec);
  EXPECT_TRUE(SameState(*model, *loaded));
  EXPECT_EQ(loaded_spec.step, 1234);
  EXPECT_EQ(loaded_spec.planes, 8);
  EXPECT_EQ(loaded_spec.height, 64);
  EXPECT_EQ(loaded_spec.note, "round trip");
}

TEST(Checkpoint, BlendModelsIsTheWeightSpaceMixAndRefusesAnotherArchitecture) {
  torch::manual_seed(3);
  DevNet a(Tiny()), b(Tiny());
  DevNet a0 = CopyModel(a);
  a->named_buffers()["depth_encoder.encoder.bn1.num_batches_tracked"].fill_(7);
  BlendModels(a, b, 0.0);  // share 0: unchanged
  for (const auto& p : a->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), a0->named_parameters()[p.key()])) << p.key();
  }
  // Hand-worked on one weight: 0.2 x 5 + 0.8 x 1 = 1.8.
  const std::string name = a->named_parameters().begin()->key();
  a->named_parameters()[name].data().fill_(1.0);
  b->named_parameters()[name].data().fill_(5.0);
  const std::string bn = "depth_encoder.encoder.bn1.running_var";
  a->named_buffers()[bn].fill_(1.0);
  b->named_buffers()[bn].fill_(3.0);
  BlendModels(a, b, 0.2);
  EXPECT_TRUE(torch::allclose(a->named_parameters()[name],
                              torch::full_like(a->named_parameters()[name], 1.8)));
  // BatchNorm statistics are mixed too: 0.8 x 1 + 0.2 x 3.
  EXPECT_TRUE(
      torch::allclose(a->named_buffers()[bn], torch::full_like(a->named_buffers()[bn], 1.4)));
  // Step counts are integers: they stay.
  EXPECT_EQ(a->named_buffers()["depth_encoder.encoder.bn1.num_batches_tracked"].item<int64_t>(), 7);
  BlendModels(a, b, 1.0);  // share 1: the other model
  for (const auto& p : a->named_parameters()) {
    EXPECT_TRUE(torch::allclose(p.value(), b->named_parameters()[p.key()])) << p.key();
  }
  DevNet other(Tiny(16));
  EXPECT_THROW(BlendModels(a, other, 0.5), c10::Error);
  EXPECT_THROW(BlendModels(a, b, 1.5), c10::Error);
}

TEST(Checkpoint, BadModelFoldersAreClearErrors) {
  testing::TempDir dir;
  torch::manual_seed(8);
  DevNet model(Tiny());
  SaveModel(dir / "m", model, {});
  EXPECT_INPUT_ERROR(LoadModel(dir / "absent"), IoError, 0, "model folder not found");
  // Truncated weights.
  const auto weights = dir / "m/model.pt";
  const auto size = std::filesystem::file_size(weights);
  std::filesystem::resize_file(weights, size / 2);
  EXPECT_INPUT_ERROR(LoadModel(dir / "m"), IoError, 0, "cannot load weights");
  // Weights of another architecture than meta.json declares.
  SaveModel(dir / "m", model, {});
  DevNet other(Tiny(16));
  SaveModel(dir / "other", other, {});
  std::filesystem::copy_file(dir / "other/model.pt", weights,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_INPUT_ERROR(LoadModel(dir / "m"), IoError, 0,
                     "another architecture than meta.json declares");
  // A meta.json with an unknown key, or that is not JSON.
  std::string meta;
  {
    std::ifstream in(dir / "other/meta.json");
    meta.assign(std::istreambuf_iterator<char>(in), {});
  }
  dir.Write("other/meta.json", meta.substr(0, meta.rfind('}')) + ", \"learning_rate\": 1}\n");
  EXPECT_INPUT_ERROR(ReadModelSpec(dir / "other"), ConfigError, 0, "unknown key 'learning_rate'");
  dir.Write("other/meta.json", "{ not json");
  EXPECT_INPUT_ERROR(ReadModelSpec(dir / "other"), IoError, 0, "not valid JSON");
}

// An untrained 8-plane model folder at 128x64 (seed 3).
void WriteSmallModel(const std::filesystem::path& dir) {
  ModelSpec spec;
  spec.planes = 8;
  spec.height = 64;
  spec.width = 128;
  DepthPoseModel::CreateUntrained(dir, spec, 3);
}

TEST(DepthPoseModel, AnyImageSizeGivesDepthAtThatSize) {
  testing::TempDir dir;
  WriteSmallModel(dir.path());
  const DepthPoseModel model = DepthPoseModel::Load(dir.path());
  cv::Mat image(150, 300, CV_8UC3);
  cv::randu(image, 0, 255);
  const PinholeCamera cam = model.DefaultCamera(300, 150);
  const DepthPrediction d = model.PredictDepth(image, cam);
  EXPECT_EQ(d.depth_m.size(), image.size());
  EXPECT_EQ(d.uncertainty_m.size(), image.size());
  const DepthPrediction again = model.PredictDepth(image, cam);
  EXPECT_EQ(cv::norm(d.depth_m, again.depth_m, cv::NORM_INF), 0.0);
  const MotionPrediction m = model.PredictMotion(image, image);
  EXPECT_LT(OrthonormalityError(m.second_from_first.topLeftCorner<3, 3>()), 1e-5);
  EXPECT_GT(m.a, 0.0);
}

TEST(DepthPoseModel, MetaJsonScaleMultipliesDepthUncertaintyAndTranslation) {
  testing::TempDir dir;
  WriteSmallModel(dir.path());
  cv::Mat a(64, 128, CV_8UC3), b(64, 128, CV_8UC3);
  cv::randu(a, 0, 255);
  cv::randu(b, 0, 255);
  {
    // A folder written before meta.json had a scale: the keys are absent.
    auto meta = nlohmann::json::parse(ReadTextFile(dir.path() / "meta.json"));
    ASSERT_EQ(meta.erase("metres_per_unit") + meta.erase("scale_source"), 2u);
    WriteFileAtomically(dir.path() / "meta.json", meta.dump(2));
  }
  const DepthPoseModel units = DepthPoseModel::Load(dir.path());  // no scale: network units
  EXPECT_EQ(units.metres_per_unit(), 1.0);
  const PinholeCamera cam = units.DefaultCamera(128, 64);
  const DepthPrediction d1 = units.PredictDepth(a, cam);
  const MotionPrediction m1 = units.PredictMotion(a, b);

  DepthPoseModel::WriteScale(dir.path(), 2.5, "a test's value");
  DepthPoseModel metric = DepthPoseModel::Load(dir.path());
  EXPECT_EQ(metric.metres_per_unit(), 2.5);
  EXPECT_EQ(metric.spec().scale_source, "a test's value");
  const DepthPrediction d2 = metric.PredictDepth(a, cam);
  EXPECT_LT(cv::norm(d2.depth_m, d1.depth_m * 2.5, cv::NORM_INF),
            1e-5 * cv::norm(d1.depth_m, cv::NORM_INF));
  EXPECT_LT(cv::norm(d2.uncertainty_m, d1.uncertainty_m * 2.5, cv::NORM_INF),
            1e-5 * cv::norm(d1.uncertainty_m, cv::NORM_INF));
  const MotionPrediction m2 = metric.PredictMotion(a, b);
  const Eigen::Vector3d t1 = m1.second_from_first.topRightCorner<3, 1>();
  const Eigen::Vector3d t2 = m2.second_from_first.topRightCorner<3, 1>();
  EXPECT_LT((t2 - 2.5 * t1).norm(), 1e-6 * t1.norm() + 1e-12);
  const Eigen::Matrix3d r1 = m1.second_from_first.topLeftCorner<3, 3>();
  const Eigen::Matrix3d r2 = m2.second_from_first.topLeftCorner<3, 3>();
  EXPECT_LT((r2 - r1).norm(), 1e-9);  // rotation is scale-free
  // A run config's override replaces it.
  metric.OverrideMetresPerUnit(1.0);
  EXPECT_EQ(cv::norm(metric.PredictDepth(a, cam).depth_m, d1.depth_m, cv::NORM_INF), 0.0);
  // A negative or malformed scale in meta.json is refused naming the file.
  std::string meta = ReadTextFile(dir.path() / "meta.json");
  const size_t at = meta.find("\"metres_per_unit\": 2.5");
  ASSERT_NE(at, std::string::npos);
  meta.replace(at, std::string("\"metres_per_unit\": 2.5").size(), "\"metres_per_unit\": -1");
  WriteFileAtomically(dir.path() / "meta.json", meta);
  try {
    (void)DepthPoseModel::Load(dir.path());
    FAIL() << "a negative scale was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("meta.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("metres_per_unit"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace devo::net
