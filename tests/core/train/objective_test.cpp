// The training objective beyond the single loss terms: L_d rendered from the source volume,
// M_o against the generator's known occlusions, finite gradients, one triplet overfitted,
// and the trainer's exact resume.
#include "core/train/objective.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/net/checkpoint.h"
#include "core/synth/synthetic_sequence.h"
#include "core/train/batch_loader.h"
#include "core/train/losses.h"
#include "core/train/trainer.h"
#include "tests/support/synth_tensors.h"
#include "tests/support/temp_dir.h"

namespace devo::train {
namespace {

// A wall at depth `wall_m` as a density volume over `planes`: opaque from the wall on.
torch::Tensor WallVolume(const torch::Tensor& plane_depth, double wall_m, int64_t h, int64_t w) {
  const torch::Tensor z = plane_depth.view({1, -1, 1, 1});
  return (z >= wall_m).to(torch::kFloat32).expand({1, plane_depth.size(1), h, w}) * 50.0;
}

TEST(DepthConsistency, NearZeroForConsistentVolumesLargeOtherwise) {
  const int64_t h = 16, w = 24;
  net::PlaneOptions po{64, 5.0, 20.0};  // dense planes around the wall: little discretisation
  const net::Planes planes = net::MakePlanes(1, po, false);
  torch::Tensor k = torch::tensor({20.0, 0.0, 11.5, 0.0, 20.0, 7.5, 0.0, 0.0, 1.0}, torch::kFloat32)
                        .view({1, 3, 3});
  // The source camera is 1 m ahead: a point at target depth z is at z - 1 in the source.
  torch::Tensor source_from_target = torch::eye(4).unsqueeze(0);
  source_from_target[0][2][3] = -1.0;
  const net::RenderOptions render;
  const torch::Tensor rays = net::RayLengthFactors(20, 20, 11.5, 7.5, h, w);
  const torch::Tensor z_t =
      net::RenderDepth(WallVolume(planes.depth, 10.0, h, w), planes.depth, rays, render).depth;
  torch::Tensor valid;
  const torch::Tensor consistent = RenderFromSourceVolume(
      WallVolume(planes.depth, 9.0, h, w), planes.depth, k, source_from_target, render, &valid);
  const torch::Tensor inconsistent = RenderFromSourceVolume(
      WallVolume(planes.depth, 6.0, h, w), planes.depth, k, source_from_target, render);
  auto ld = [&](const torch::Tensor& z_st) {
    return ((z_st - z_t).abs() / (z_st + z_t) * valid).sum().item<double>() /
           valid.sum().item<double>();
  };
  EXPECT_GT(valid.mean().item<double>(), 0.5);
  EXPECT_LT(ld(consistent), 0.03);
  EXPECT_GT(ld(inconsistent), 0.08);
  EXPECT_NEAR(z_t.mean().item<double>(), 10.0, 0.8);
}

// Target-frame depth of frame a's pixels seen from frame b, with the generator's exact rays.
TEST(OcclusionMask, FindsTheGeneratorsOcclusions) {
  SynthOptions o;
  o.frames = 6;
  o.seed = 4;
  o.width = 320;
  o.height = 96;
  o.supersample = 1;
  o.moving_objects = 0;
  const SyntheticSequence seq(o);
  const SynthFrame ft = seq.Render(3), fs = seq.Render(0);  // a wide baseline: more occlusion
  const PinholeCamera& cam = seq.camera();
  const Pose source_from_target = InverseRigid(fs.world_from_cam) * ft.world_from_cam;
  auto to_tensor = [](const cv::Mat& m) {
    return torch::from_blob(const_cast<float*>(m.ptr<float>()), {1, 1, m.rows, m.cols},
                            torch::kFloat32)
        .clone();
  };
  const torch::Tensor dt = to_tensor(ft.depth_m), ds = to_tensor(fs.depth_m);
  torch::Tensor k =
      torch::tensor({cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0}, torch::kFloat32)
          .view({1, 3, 3});
  torch::Tensor t =
      torch::from_blob(const_cast<double*>(source_from_target.data()), {4, 4}, torch::kFloat64)
          .t()
          .contiguous()
          .to(torch::kFloat32)
          .unsqueeze(0);
  const Projection proj = ProjectIntoSource(dt, k, t);
  const torch::Tensor zs = torch::nn::functional::grid_sample(
      ds, proj.grid,
      torch::nn::functional::GridSampleFuncOptions().mode(torch::kNearest).align_corners(true));
  const torch::Tensor keep = OcclusionMask(proj.depth, zs, 0.1);
  // Truth: cast the exact source ray through the projection; occluded when it stops well
  // before the point.
  int tp = 0, fp = 0, fn = 0, considered = 0;
  for (int v = 0; v < o.height; ++v) {
    for (int u = 0; u < o.width; ++u) {
      const float z = ft.depth_m.at<float>(v, u);
      if (z <= 0 || z > 60) continue;
      if (proj.valid[0][0][v][u].item<float>() < 0.5) continue;
      const Eigen::Vector3d pt((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
      const Eigen::Vector3d ps =
          source_from_target.topLeftCorner<3, 3>() * pt + source_from_target.topRightCorner<3, 1>();
      const double su = cam.fx * ps.x() / ps.z() + cam.cx, sv = cam.fy * ps.y() / ps.z() + cam.cy;
      const SynthRay ray = seq.Cast(0, su, sv);
      const bool occluded = ray.depth_m > 0 && ray.depth_m < ps.z() * 0.85;
      const bool marked = keep[0][0][v][u].item<float>() < 0.5;
      ++considered;
      tp += occluded && marked;
      fp += !occluded && marked;
      fn += occluded && !marked;
    }
  }
  const double precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0;
  const double recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0;
  std::printf(
      "M_o on a 3-frame baseline: %d pixels, %d truly occluded; precision %.3f recall %.3f\n",
      considered, tp + fn, precision, recall);
  ASSERT_GT(tp + fn, 50) << "the pair should have occlusions";
  EXPECT_GT(precision, 0.6);
  EXPECT_GT(recall, 0.6);
}

// One in-memory triplet of a synthetic sequence.
class OneTriplet final : public TripletDataset {
 public:
  OneTriplet() {
    SynthOptions o;
    o.frames = 3;
    o.seed = 8;
    o.width = 96;
    o.height = 64;
    o.supersample = 2;
    o.moving_objects = 0;
    const SyntheticSequence seq(o);
    for (int i = 0; i < 3; ++i)
      frames_[static_cast<size_t>(i)] = seq.Render(static_cast<size_t>(i)).image;
    camera_ = seq.camera();
  }
  size_t size() const override { return 1; }
  Triplet Load(size_t) const override {
    Triplet t;
    t.bgr = {frames_[1], frames_[0], frames_[2]};
    t.camera = camera_;
    t.id = "synthetic";
    return t;
  }
  std::string Describe() const override { return "one triplet"; }

 private:
  std::array<cv::Mat, 3> frames_;
  PinholeCamera camera_;
};

net::DevNetConfig TinyConfig() {
  net::DevNetConfig c;
  c.height = 64;
  c.width = 96;
  c.planes = 16;
  c.min_depth_m = 1.0;
  c.softplus_density = true;
  return c;
}

// The objective evaluated on the generator's exact geometry: its global structure must prefer
// the truth. This is what a from-scratch training relies on; a wrong pose, plane or
// brightness convention shows here as a degenerate solution that scores as well as the truth.
class GroundTruthObjective : public ::testing::Test {
 protected:
  static constexpr int64_t kH = 96, kW = 320;
  GroundTruthObjective() {
    SynthOptions o;
    o.frames = 6;
    o.seed = 21;
    o.width = kW;
    o.height = kH;
    o.supersample = 2;
    o.moving_objects = 0;
    o.brightness_changes = false;
    const SyntheticSequence seq(o);
    // Frames (target, prev, next) = (3, 2, 4).
    const std::array<size_t, 3> index{3, 2, 4};
    std::array<SynthFrame, 3> f;
    for (size_t i = 0; i < 3; ++i) f[i] = seq.Render(index[i]);
    std::vector<torch::Tensor> colour, depth;
    for (size_t i = 0; i < 3; ++i) {
      colour.push_back(testing::FromImage(f[i].image));
      // Sky (depth 0) at the far end of the plane range.
      const torch::Tensor d = testing::FromDepth(f[i].depth_m);
      depth.push_back(torch::where(d > 0, d, torch::full_like(d, 100.0)));
    }
    batch_.colour = torch::stack(colour, 1);  // [1, 3, 3, H, W]
    batch_.colour_aug = batch_.colour;
    batch_.k = testing::Intrinsics(seq.camera());
    true_depth_ = depth[0];
    source_depth_ = {depth[1], depth[2]};
    prev_from_target_ = InverseRigid(f[1].world_from_cam) * f[0].world_from_cam;
    next_from_target_ = InverseRigid(f[2].world_from_cam) * f[0].world_from_cam;
    options_.depth_consistency = false;  // L_d needs volumes; it is tested above
    planes_ = net::MakePlanes(1, {24, 0.1, 100.0}, false);
  }

  // The objective of `target_depth` (all four scales from it) with relative poses whose
  // translations are scaled by `t_scale`, the sources' depths scaled alike.
  double Loss(const torch::Tensor& target_depth, double t_scale, const Pose& prev, const Pose& next,
              double a_prev = 1, double b_prev = 0) const {
    Predictions p;
    for (int s = 0; s < 4; ++s) {
      net::RenderOutput r;
      r.depth = s == 0 ? target_depth
                       : torch::nn::functional::interpolate(
                             target_depth, torch::nn::functional::InterpolateFuncOptions()
                                               .size(std::vector<int64_t>{kH >> s, kW >> s})
                                               .mode(torch::kNearest));
      p.target.render.push_back(r);
    }
    for (size_t j = 0; j < 2; ++j) {
      net::RenderOutput r;
      r.depth = source_depth_[j] * t_scale;
      p.sources[j].render.push_back(r);
    }
    Pose pv = prev, nx = next;
    pv.topRightCorner<3, 1>() *= t_scale;
    nx.topRightCorner<3, 1>() *= t_scale;
    p.motion.prev_from_target = testing::FromPose(pv);
    p.motion.next_from_target = testing::FromPose(nx);
    p.motion.a_prev = torch::full({1}, a_prev);
    p.motion.b_prev = torch::full({1}, b_prev);
    p.motion.a_next = torch::ones({1});
    p.motion.b_next = torch::zeros({1});
    return ComputeLoss(batch_, p, planes_, options_, net::RenderOptions{}).total.item<double>();
  }

  Batch batch_;
  torch::Tensor true_depth_;
  std::array<torch::Tensor, 2> source_depth_;
  Pose prev_from_target_, next_from_target_;
  TrainLossOptions options_;
  net::Planes planes_;
};

TEST_F(GroundTruthObjective, TruthBeatsDegenerateDepths) {
  const double truth = Loss(true_depth_, 1, prev_from_target_, next_from_target_);
  const double median = true_depth_.median().item<double>();
  const double constant =
      Loss(torch::full_like(true_depth_, median), 1, prev_from_target_, next_from_target_);
  // Inverted: near becomes far around the median (the first demo model's failure).
  const double inverted =
      Loss(median * median / true_depth_, 1, prev_from_target_, next_from_target_);
  std::printf("objective at the true geometry %.4f, constant depth %.4f, inverted depth %.4f\n",
              truth, constant, inverted);
  EXPECT_LT(truth, 0.8 * constant);
  EXPECT_LT(truth, 0.8 * inverted);
}

TEST_F(GroundTruthObjective, InvariantToTheGlobalScale) {
  // Depths and translations scaled together project every pixel to the same place; M_o and
  // the smoothness of the mean-normalised disparity are scale-free too.
  const double truth = Loss(true_depth_, 1, prev_from_target_, next_from_target_);
  const double scaled = Loss(true_depth_ * 0.05, 0.05, prev_from_target_, next_from_target_);
  EXPECT_NEAR(scaled, truth, 1e-3 * truth);
}

TEST_F(GroundTruthObjective, TruthBeatsWrongPoses) {
  const double truth = Loss(true_depth_, 1, prev_from_target_, next_from_target_);
  // Rotation instead of translation: the camera turned 2 deg, standing still.
  Pose turn = Pose::Identity();
  turn.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const double rotation = Loss(true_depth_, 1, turn, InverseRigid(turn));
  // Source roles swapped (a sign error in the pair convention).
  const double swapped = Loss(true_depth_, 1, next_from_target_, prev_from_target_);
  std::printf("objective: truth %.4f, rotation only %.4f, swapped sources %.4f\n", truth, rotation,
              swapped);
  EXPECT_LT(truth, 0.8 * rotation);
  EXPECT_LT(truth, 0.8 * swapped);
}

TEST_F(GroundTruthObjective, BrightnessTransformUndoesAnExposureChange) {
  // Darken the previous frame: I'_prev = 0.8 I_prev + 0.05 = a I_target + b with the
  // convention of objective.h, so (a, b) = (0.8, 0.05) undoes it and (1, 0) does not.
  batch_.colour.select(1, 1).mul_(0.8).add_(0.05);
  const double right = Loss(true_depth_, 1, prev_from_target_, next_from_target_, 0.8, 0.05);
  const double none = Loss(true_depth_, 1, prev_from_target_, next_from_target_, 1.0, 0.0);
  const double inverse =
      Loss(true_depth_, 1, prev_from_target_, next_from_target_, 1.0 / 0.8, -0.05 / 0.8);
  std::printf("brightness: true (a, b) %.4f, none %.4f, inverse %.4f\n", right, none, inverse);
  EXPECT_LT(right, 0.95 * none);
  EXPECT_LT(right, 0.95 * inverse);
}

TEST_F(GroundTruthObjective, DepthConsistencyPrefersTheTrueVolumes) {
  // L_d renders each source's density volume along the target's rays and compares with the
  // target's depth. Volumes made from the generator's depths (opaque from the true depth on,
  // 192 planes) are consistent with the true target depth; sources 30 % too deep, or the true
  // volumes seen through a wrong motion, are not (measured: 0.019, 0.070, 0.045).
  const net::Planes planes = net::MakePlanes(1, {192, 1.0, 100.0}, false);
  auto volume = [&](const torch::Tensor& depth) {
    return (planes.depth.view({1, -1, 1, 1}) >= depth).to(torch::kFloat32) * 50.0;
  };
  TrainLossOptions o = options_;
  o.depth_consistency = true;
  o.occlusion_mask = true;  // M_o: what a source cannot see is not compared (measured: without
                            // it the disocclusions alone give the true volumes 0.056)
  o.scales = 1;
  auto ld = [&](double source_scale, const Pose& prev, const Pose& next) {
    Predictions p;
    net::RenderOutput target;
    target.depth = true_depth_;
    p.target.render.push_back(target);
    for (size_t j = 0; j < 2; ++j) {
      net::RenderOutput r;
      r.depth = source_depth_[j] * source_scale;
      p.sources[j].render.push_back(r);
      p.sources[j].sigma.push_back(volume(r.depth));
    }
    p.motion.prev_from_target = testing::FromPose(prev);
    p.motion.next_from_target = testing::FromPose(next);
    p.motion.a_prev = p.motion.a_next = torch::ones({1});
    p.motion.b_prev = p.motion.b_next = torch::zeros({1});
    return ComputeLoss(batch_, p, planes, o, net::RenderOptions{}).depth_consistency;
  };
  const double truth = ld(1.0, prev_from_target_, next_from_target_);
  const double deeper = ld(1.3, prev_from_target_, next_from_target_);
  Pose shifted_prev = prev_from_target_, shifted_next = next_from_target_;
  shifted_prev(0, 3) += 0.5;  // half a metre sideways
  shifted_next(0, 3) += 0.5;
  const double moved = ld(1.0, shifted_prev, shifted_next);
  std::printf("L_d: true volumes %.4f, sources 30 %% deeper %.4f, motion 0.5 m off %.4f\n", truth,
              deeper, moved);
  EXPECT_LT(truth, 0.03);
  EXPECT_GT(deeper, 2.5 * truth);
  EXPECT_GT(moved, 1.8 * truth);
}

// Hand-worked: two samples of two pixels, in a batch of four.
TEST(Distillation, MeanAbsoluteLogRatioOverTheBatchWithTheTeachersGradientCut) {
  torch::Tensor depth = torch::tensor({2.0, 1.0, 3.0, 3.0}).view({2, 1, 1, 2}).requires_grad_();
  torch::Tensor teacher = torch::tensor({1.0, 1.0, 1.0, 6.0}).view({2, 1, 1, 2}).requires_grad_();
  const torch::Tensor l = DistillationLoss(depth, teacher, 4);
  // Sample 1: (ln 2 + 0) / 2; sample 2: (ln 3 + ln 2) / 2; over 4 samples.
  const double expected = (std::log(2.0) / 2 + (std::log(3.0) + std::log(2.0)) / 2) / 4;
  EXPECT_NEAR(l.item<double>(), expected, 1e-6);
  l.backward();
  EXPECT_FALSE(teacher.grad().defined());
  // d/dD |ln D - ln T| / (2 pixels * 4) = sign / (8 D); at D = T (pixel 2) the subgradient 0.
  const auto g = depth.grad().view({-1});
  EXPECT_NEAR(g[0].item<double>(), 1.0 / 16, 1e-7);
  EXPECT_NEAR(g[1].item<double>(), 0.0, 1e-7);
  EXPECT_NEAR(g[2].item<double>(), 1.0 / 24, 1e-7);
  EXPECT_NEAR(g[3].item<double>(), -1.0 / 24, 1e-7);
  // Scale matters (it pins the metric depth of the replayed frames, not only its shape).
  EXPECT_NEAR(DistillationLoss(teacher.detach() * 2, teacher.detach(), 2).item<double>(),
              std::log(2.0), 1e-6);
  EXPECT_THROW(DistillationLoss(depth, teacher, 1), c10::Error);
}

TEST(Objective, TrainingPlanesAreRandomOnlyForADecoderThatSeesThem) {
  net::DevNetConfig paper = TinyConfig();
  net::DevNetConfig released = TinyConfig();
  released.decoder = "released";
  auto gen = at::detail::createCPUGenerator(11);
  const net::Planes centres = net::MakePlanes(3, paper.plane_options(), false);
  // The released decoder (no plane input) trains on the bin centres it is evaluated with.
  const net::Planes r = TrainingPlanes(released, 3, gen);
  EXPECT_TRUE(torch::equal(r.depth, centres.depth));
  EXPECT_TRUE(torch::equal(r.disparity, centres.disparity));
  // The paper's decoder gets one random plane per bin and image: off the centres, inside the
  // bins (disparity increasing within [0, 1]), and different between images.
  const net::Planes p = TrainingPlanes(paper, 3, gen);
  EXPECT_GT((p.disparity - centres.disparity).abs().max().item<double>(), 1e-3);
  EXPECT_GT((p.disparity[0] - p.disparity[1]).abs().max().item<double>(), 1e-3);
  const int64_t k = paper.planes;
  const torch::Tensor d = p.disparity;
  EXPECT_GE(d.min().item<double>(), 0.0);
  EXPECT_LE(d.max().item<double>(), 1.0);
  EXPECT_TRUE((d.narrow(1, 1, k - 1) - d.narrow(1, 0, k - 1)).abs().min().item<double>() > 0);
}

TEST(Objective, EachSampleIsRenderedWithItsOwnIntrinsics) {
  // A batch of the same triplet twice, the second with its principal point mirrored (as a
  // flipped sample has): each sample's depth must be the one rendered with its own
  // intrinsics (the renderer used sample 0's for the whole batch).
  torch::manual_seed(5);
  net::DevNet model(TinyConfig());
  model->eval();  // batch-independent BatchNorm: the batch equals its samples one by one
  const OneTriplet data;
  TrainAugmentOptions no_aug{false, false};
  const Batch one = MakeBatch(data, {0}, 64, 96, no_aug, 1, 0);
  Batch batch;
  batch.colour = torch::cat({one.colour, one.colour}, 0);
  batch.colour_aug = torch::cat({one.colour_aug, one.colour_aug}, 0);
  torch::Tensor k1 = one.k.clone();
  k1[0][0][2] = 95.0 - one.k[0][0][2].item<double>() + 7.0;  // mirrored and moved off-centre
  batch.k = torch::cat({one.k, k1}, 0);
  batch.ids = {"a", "b"};
  const net::Planes planes = net::MakePlanes(2, model->config().plane_options(), false);
  torch::NoGradGuard no_grad;
  TrainLossOptions o;
  o.occlusion_mask = false;
  o.depth_consistency = false;
  const Predictions pred = Predict(model, batch, planes, o);
  const net::Planes p1{planes.depth.narrow(0, 0, 1), planes.disparity.narrow(0, 0, 1)};
  const torch::Tensor image = one.colour_aug.select(1, 0);
  for (int64_t i = 0; i < 2; ++i) {
    const torch::Tensor ki = batch.k[i];
    const net::DepthOutputs alone =
        model->PredictDepth(image, p1, ki[0][0].item<double>(), ki[1][1].item<double>(),
                            ki[0][2].item<double>(), ki[1][2].item<double>(), true);
    for (size_t s = 0; s < 4; ++s) {
      const torch::Tensor got = pred.target.render[s].depth.narrow(0, i, 1);
      EXPECT_LT((got - alone.render[s].depth).abs().max().item<double>(), 1e-5)
          << "sample " << i << " scale " << s;
    }
  }
  // The two intrinsics render differently (so the check above can tell them apart).
  const torch::Tensor k0 = batch.k[0];
  const net::DepthOutputs with_k0 =
      model->PredictDepth(image, p1, k0[0][0].item<double>(), k0[1][1].item<double>(),
                          k0[0][2].item<double>(), k0[1][2].item<double>(), true);
  EXPECT_GT((pred.target.render[0].depth.narrow(0, 1, 1) - with_k0.render[0].depth)
                .abs()
                .max()
                .item<double>(),
            1e-4);
}

TEST(Objective, GradientsFiniteAndOneTripletOverfits) {
  torch::manual_seed(3);
  net::DevNet model(TinyConfig());
  model->train();
  const OneTriplet data;
  TrainAugmentOptions no_aug{false, false};
  const Batch batch = MakeBatch(data, {0}, 64, 96, no_aug, 1, 0);
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  TrainLossOptions o;
  double first = 0, last = 0;
  const int steps = 40;
  for (int s = 0; s < steps; ++s) {
    auto gen = at::detail::createCPUGenerator(100 + s);
    const net::Planes planes = net::MakePlanes(1, model->config().plane_options(), true, gen);
    LossTerms terms = ComputeLoss(model, batch, planes, o);
    adam.zero_grad();
    terms.total.backward();
    if (s == 0) {
      first = terms.total.item<double>();
      int with_grad = 0;
      for (const auto& p : model->parameters()) {
        if (!p.grad().defined()) continue;
        ASSERT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
        with_grad += p.grad().abs().sum().item<double>() > 0 ? 1 : 0;
      }
      EXPECT_GT(with_grad, 50) << "most parameters should get a gradient";
      EXPECT_GT(terms.depth_consistency, 0.0);
    }
    adam.step();
    last = terms.total.item<double>();
  }
  std::printf("overfitting one triplet: loss %.4f -> %.4f in %d steps\n", first, last, steps);
  EXPECT_LT(last, first / 1.5);
}

TEST(Trainer, ResumeContinuesExactly) {
  devo::testing::TempDir dir;
  SynthOptions o;
  o.frames = 8;
  o.seed = 2;
  o.width = 96;
  o.height = 64;
  o.supersample = 1;
  WriteKittiSequence(SyntheticSequence(o), dir / "data");
  TrainConfig c;
  c.data.root = (dir / "data").string();
  c.model.height = 64;
  c.model.width = 96;
  c.model.planes = 8;
  c.model.min_depth_m = 1.0;
  c.model.softplus_density = true;
  c.optim.batch_size = 2;
  c.optim.max_steps = 4;
  c.optim.checkpoint_every = 2;
  c.optim.prefetch = 1;
  TrainHooks quiet;
  quiet.show_progress = false;
  const TrainSummary whole = RunTraining(c, dir / "whole", false, quiet);
  EXPECT_EQ(whole.steps, 4);
  TrainConfig half = c;
  half.optim.max_steps = 2;
  RunTraining(half, dir / "split", false, quiet);
  EXPECT_THROW(RunTraining(c, dir / "split", false, quiet), ConfigError);  // needs --resume
  const TrainSummary resumed = RunTraining(c, dir / "split", true, quiet);
  EXPECT_EQ(resumed.resumed_from, 2);
  EXPECT_EQ(resumed.steps, 4);
  net::DevNet a = net::LoadModel(dir / "whole" / "model");
  net::DevNet b = net::LoadModel(dir / "split" / "model");
  const auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& p : pa) {
    ASSERT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  }
  // The logs agree step by step (apart from wall time).
  auto losses = [](const std::filesystem::path& log) {
    std::vector<double> out;
    for (const auto& line : ReadTextLines(log)) {
      if (!line.text.empty())
        out.push_back(nlohmann::json::parse(line.text).at("loss").get<double>());
    }
    return out;
  };
  EXPECT_EQ(losses(dir / "whole" / "train_log.jsonl"), losses(dir / "split" / "train_log.jsonl"));
  EXPECT_EQ(losses(dir / "whole" / "train_log.jsonl").size(), 4u);
}

TEST(Trainer, HalfPrecisionModelRoundTrip) {
  devo::testing::TempDir dir;
  torch::manual_seed(5);
  net::DevNet model(TinyConfig());
  ModelSpec spec = net::SpecFromConfig(model->config());
  spec.storage = "float16";
  net::SaveModel(dir / "m", model, spec);
  ModelSpec read;
  net::DevNet back = net::LoadModel(dir / "m", &read);
  EXPECT_EQ(read.storage, "float16");
  const auto p = back->named_parameters();
  for (const auto& q : model->named_parameters()) {
    ASSERT_EQ(p[q.key()].scalar_type(), torch::kFloat32);
    ASSERT_TRUE(torch::allclose(p[q.key()], q.value(), 1e-3, 1e-3)) << q.key();
  }
}

}  // namespace
}  // namespace devo::train
