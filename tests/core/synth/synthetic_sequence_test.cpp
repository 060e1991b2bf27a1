#include "core/synth/synthetic_sequence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/common/error.h"
#include "core/io/image_io.h"
#include "core/io/kitti_odometry.h"
#include "core/io/trajectory_io.h"
#include "core/synth/frame_faults.h"
#include "core/synth/look.h"
#include "core/synth/street_world.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

SynthOptions Small(int frames, uint64_t seed, int width = 320, int height = 96,
                   int supersample = 1) {
  SynthOptions o;
  o.frames = frames;
  o.seed = seed;
  o.width = width;
  o.height = height;
  o.supersample = supersample;
  return o;
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Projects pixel (u, v) of frame a with depth z into frame b: (u', v', z').
Eigen::Vector3d Reproject(const SyntheticSequence& seq, const Pose& world_from_a,
                          const Pose& world_from_b, double u, double v, double z) {
  const Eigen::Vector3d p_a = seq.camera().Backproject(u, v, z);
  const Eigen::Vector3d p_b =
      (InverseRigid(world_from_b) * world_from_a * p_a.homogeneous()).head<3>();
  const auto uv = seq.camera().Project(p_b);
  if (!uv) return Eigen::Vector3d(-1, -1, -1);
  return Eigen::Vector3d(uv->x(), uv->y(), p_b.z());
}

// True when the ray of frame `other` through (q.x, q.y) hits the world point of pixel (u, v)
// at depth z in frame `from` (posed at world_from_a): the same surface point, to rounding.
bool SeesSamePoint(const SyntheticSequence& seq, const Pose& world_from_a, double u, double v,
                   double z, size_t other, const Eigen::Vector3d& q) {
  const SynthRay ray = seq.Cast(other, q.x(), q.y());
  if (ray.depth_m <= 0.0) return false;
  const Eigen::Vector3d x_a =
      (world_from_a * seq.camera().Backproject(u, v, z).homogeneous()).head<3>();
  const Eigen::Vector3d x_b =
      (seq.WorldFromCam(other) * seq.camera().Backproject(q.x(), q.y(), ray.depth_m).homogeneous())
          .head<3>();
  return (x_a - x_b).norm() < 1e-5 * (1.0 + z);
}

TEST(SynthPath, StartsAtTheOriginAndDrivesLikeACar) {
  const SyntheticSequence seq(Small(600, 4));
  EXPECT_TRUE(seq.WorldFromCam(0).isApprox(Pose::Identity(), 1e-12));
  double min_yaw_rate = 0.0, max_yaw_rate = 0.0;
  for (size_t i = 1; i < seq.size(); ++i) {
    const Pose rel = InverseRigid(seq.WorldFromCam(i - 1)) * seq.WorldFromCam(i);
    const double step = rel.topRightCorner<3, 1>().norm();
    EXPECT_GT(step, 0.45) << i;
    EXPECT_LT(step, 1.6) << i;
    // Mostly forward motion, small pitch/roll changes.
    EXPECT_GT(rel(2, 3), 0.9 * step) << i;
    const Eigen::Vector3d forward = seq.WorldFromCam(i).block<3, 1>(0, 2);
    EXPECT_LT(std::fabs(forward.y()), std::sin(2.0 * M_PI / 180.0)) << i;
    const double yaw_rate = std::atan2(rel(0, 2), rel(2, 2));
    min_yaw_rate = std::min(min_yaw_rate, yaw_rate);
    max_yaw_rate = std::max(max_yaw_rate, yaw_rate);
  }
  EXPECT_LT(min_yaw_rate, -0.004);  // curves of both signs (radius under ~250 m)
  EXPECT_GT(max_yaw_rate, 0.004);
  EXPECT_NEAR(seq.Gain(0), 1.0, 1e-12);
  EXPECT_NEAR(seq.Bias(0), 0.0, 1e-12);
}

TEST(SynthPath, StopsBringTheCarToAHalt) {
  SynthOptions o = Small(300, 2);
  o.stops = true;
  const SyntheticSequence seq(o);
  int standing = 0;
  for (size_t i = 1; i < seq.size(); ++i) {
    const double step = (seq.WorldFromCam(i).topRightCorner<3, 1>() -
                         seq.WorldFromCam(i - 1).topRightCorner<3, 1>())
                            .norm();
    if (step < 0.02) ++standing;
  }
  EXPECT_GE(standing, 10);
}

TEST(SynthRender, SameSeedSameBytesOtherSeedOtherWorld) {
  const SyntheticSequence a(Small(5, 11)), b(Small(5, 11)), c(Small(5, 12));
  const SynthFrame fa = a.Render(3), fb = b.Render(3), fc = c.Render(3);
  EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_m, fb.depth_m, cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(fa.image, fc.image, diff);
  EXPECT_GT(cv::mean(diff)[0], 10.0);  // a different street
}

TEST(SynthRender, FramesLookLikeAStreet) {
  const SyntheticSequence seq(Small(2, 5, 640, 192, 1));
  const SynthFrame f = seq.Render(0);
  // Sky at the top centre (depth 0), road below the horizon at the bottom centre.
  EXPECT_EQ(f.depth_m.at<float>(2, 320), 0.0f);
  const float road = f.depth_m.at<float>(188, 320);
  EXPECT_GT(road, 1.0f);
  EXPECT_LT(road, 15.0f);
  const int sky = cv::countNonZero(f.depth_m == 0);
  EXPECT_GT(sky, 640 * 192 / 50);
  EXPECT_LT(sky, 640 * 192 / 2);
  // The car ahead in the camera's lane is marked as moving; most pixels are not.
  const int moving = cv::countNonZero(f.moving);
  EXPECT_GT(moving, 100);
  EXPECT_LT(moving, 640 * 192 / 5);
  // Texture: strong local gradients in the image.
  cv::Mat grey, gx;
  cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
  cv::Sobel(grey, gx, CV_32F, 1, 0);
  EXPECT_GT(cv::mean(cv::abs(gx))[0], 8.0);
}

TEST(SynthGeometry, ReprojectionLandsOnTheSameSurfacePoint) {
  const SyntheticSequence seq(Small(6, 7, 320, 96, 1));
  const SynthFrame f = seq.Render(4);
  for (const int other : {5, 2}) {
    int checked = 0, same_point = 0;
    for (int v = 0; v < f.depth_m.rows; v += 2) {
      for (int u = 0; u < f.depth_m.cols; u += 2) {
        const float z = f.depth_m.at<float>(v, u);
        if (z <= 0.0f || f.moving.at<uint8_t>(v, u) != 0) continue;
        // The stored depth is the exact depth of the pixel-centre ray (float rounding).
        if ((u + v) % 64 == 0) {
          EXPECT_NEAR(seq.Cast(4, u, v).depth_m, z, 1e-6 * z);
        }
        const Eigen::Vector3d q =
            Reproject(seq, f.world_from_cam, seq.WorldFromCam(other), u, v, z);
        if (q.z() <= 0.0 || !seq.camera().Contains(q.head<2>())) continue;
        ++checked;
        if (SeesSamePoint(seq, f.world_from_cam, u, v, z, other, q)) ++same_point;
      }
    }
    ASSERT_GT(checked, 3000);
    const double fraction = static_cast<double>(same_point) / checked;
    // Static, unoccluded points reproject exactly; the rest are occluded in the other frame.
    EXPECT_GT(fraction, 0.85) << "frame 4 -> " << other;
  }
  // A wrong pose (another frame's) breaks it: the check can fail.
  int checked = 0, same_point = 0;
  for (int v = 0; v < f.depth_m.rows; v += 3) {
    for (int u = 0; u < f.depth_m.cols; u += 3) {
      const float z = f.depth_m.at<float>(v, u);
      if (z <= 0.0f) continue;
      Pose wrong = seq.WorldFromCam(5);
      wrong(0, 3) += 0.05;
      const Eigen::Vector3d q = Reproject(seq, f.world_from_cam, wrong, u, v, z);
      if (q.z() <= 0.0 || !seq.camera().Contains(q.head<2>())) continue;
      ++checked;
      if (SeesSamePoint(seq, f.world_from_cam, u, v, z, 5, q)) ++same_point;
    }
  }
  EXPECT_LT(static_cast<double>(same_point) / checked, 0.01);
}

// Mean absolute photometric error of warping frame b into frame a with `a_from_b`-consistent
// pose `world_from_b_used`, over static pixels of a that are unoccluded in b (exact geometry),
// brightness undone. Returns the error in [0, 1] units and the pixel count.
std::pair<double, int> WarpError(const SyntheticSequence& seq, const SynthFrame& a,
                                 const SynthFrame& b, size_t b_index,
                                 const Pose& world_from_b_used) {
  const int w = a.image.cols, h = a.image.rows;
  cv::Mat map_x(h, w, CV_32FC1, cv::Scalar(-1)), map_y(h, w, CV_32FC1, cv::Scalar(-1));
  cv::Mat valid(h, w, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = a.depth_m.at<float>(v, u);
      if (z <= 0.0f || a.moving.at<uint8_t>(v, u) != 0) continue;
      // Pixels on a depth edge mix two surfaces in their anti-aliased colour: not a single
      // static surface point, so left out.
      bool edge = false;
      for (int dv = -1; dv <= 1 && !edge; ++dv) {
        for (int du = -1; du <= 1 && !edge; ++du) {
          const int uu = std::clamp(u + du, 0, w - 1), vv = std::clamp(v + dv, 0, h - 1);
          const float zn = a.depth_m.at<float>(vv, uu);
          edge = zn <= 0.0f || std::fabs(zn - z) > 0.05f * z || a.moving.at<uint8_t>(vv, uu) != 0;
        }
      }
      if (edge) continue;
      const Eigen::Vector3d q_true = Reproject(seq, a.world_from_cam, b.world_from_cam, u, v, z);
      if (q_true.z() <= 0.0 || q_true.x() < 1 || q_true.y() < 1 || q_true.x() > w - 2 ||
          q_true.y() > h - 2)
        continue;
      const SynthRay ray = seq.Cast(b_index, q_true.x(), q_true.y());
      if (ray.moving || ray.depth_m <= 0.0 ||
          std::fabs(ray.depth_m - q_true.z()) > 1e-4 * q_true.z())
        continue;
      const Eigen::Vector3d q = Reproject(seq, a.world_from_cam, world_from_b_used, u, v, z);
      if (q.z() <= 0.0) continue;
      map_x.at<float>(v, u) = static_cast<float>(q.x());
      map_y.at<float>(v, u) = static_cast<float>(q.y());
      valid.at<uint8_t>(v, u) = 255;
    }
  }
  cv::Mat warped;
  cv::remap(b.image, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  double sum = 0.0;
  int n = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (!valid.at<uint8_t>(v, u)) continue;
      const cv::Vec3b pa = a.image.at<cv::Vec3b>(v, u), pb = warped.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        if (pa[c] == 0 || pa[c] == 255 || pb[c] == 0 || pb[c] == 255) continue;  // clipped
        const double ia = (pa[c] / 255.0 - a.bias) / a.gain;
        const double ib = (pb[c] / 255.0 - b.bias) / b.gain;
        sum += std::fabs(ia - ib);
        ++n;
      }
    }
  }
  return {n > 0 ? sum / n : 1.0, n};
}

TEST(SynthPhotometry, WarpingWithTruthIsConsistentAndPerturbationIsNot) {
  SynthOptions o = Small(12, 3, 640, 192, 3);
  const SyntheticSequence seq(o);
  const size_t t = 10;
  const SynthFrame a = seq.Render(t), b = seq.Render(t + 1);
  ASSERT_GT(std::fabs(b.gain - a.gain) + std::fabs(b.bias - a.bias), 1e-4);  // exposure changed
  const auto [truth, n] = WarpError(seq, a, b, t + 1, b.world_from_cam);
  ASSERT_GT(n, 100000);
  EXPECT_LT(truth, 2.0 / 255.0);
  // 2 % of the frame-to-frame motion, sideways.
  Pose rel = InverseRigid(a.world_from_cam) * b.world_from_cam;
  rel(0, 3) += 0.02 * rel.topRightCorner<3, 1>().norm();
  const auto [perturbed, m] = WarpError(seq, a, b, t + 1, a.world_from_cam * rel);
  EXPECT_GT(perturbed, 1.5 * truth)
      << "truth " << truth * 255 << "/255, perturbed " << perturbed * 255 << "/255";
  std::printf("photometric MAE: truth %.3f/255 over %d values, 2%% perturbed %.3f/255\n",
              truth * 255, n, perturbed * 255);
}

TEST(SynthOutput, KittiLayoutReadsBackWithTheFoundationReader) {
  testing::TempDir dir;
  SynthOptions o = Small(4, 9);
  o.sequence = "07";
  const SyntheticSequence seq(o);
  WriteKittiSequence(seq, dir.path());
  const auto kitti = KittiOdometrySequence::Open(dir.path(), "07");
  ASSERT_EQ(kitti.size(), 4u);
  EXPECT_EQ(kitti.camera_index(), 2);
  EXPECT_NEAR(kitti.camera().fx, seq.camera().fx, 1e-9);
  EXPECT_NEAR(kitti.camera().cy, seq.camera().cy, 1e-9);
  EXPECT_NEAR(kitti.timestamps_s()[3], 0.3, 1e-9);
  const SynthFrame f = seq.Render(2);
  EXPECT_EQ(cv::norm(kitti.LoadImage(2), f.image, cv::NORM_INF), 0.0);
  const cv::Mat depth = ReadDepthPng(dir / "sequences/07/depth_2/000002.png");
  cv::Mat err;
  cv::absdiff(depth, f.depth_m, err);
  double max_err = 0.0;
  cv::minMaxLoc(err, nullptr, &max_err, nullptr, nullptr, f.depth_m < 255.0f);
  EXPECT_LE(max_err, 0.5 / 256.0 + 1e-6);
  ASSERT_TRUE(kitti.GroundTruthPath().has_value());
  const Trajectory gt = ReadTrajectory(*kitti.GroundTruthPath());
  ASSERT_EQ(gt.size(), 4u);
  EXPECT_LT((gt.world_from_cam[3] - seq.WorldFromCam(3)).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_TRUE(std::filesystem::exists(dir / "sequences/07/moving_2/000000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "sequences/07/image_0/000003.png"));
  // Same seed, same bytes on disk.
  testing::TempDir again;
  WriteKittiSequence(SyntheticSequence(o), again.path());
  for (const char* f2 : {"sequences/07/image_2/000003.png", "sequences/07/depth_2/000001.png",
                         "poses/07.txt", "sequences/07/calib.txt", "sequences/07/brightness.txt"}) {
    EXPECT_EQ(Slurp(dir / f2), Slurp(again / f2)) << f2;
  }
}

TEST(SynthOptions, InvalidOptionsAreConfigErrors) {
  SynthOptions o;
  o.frames = 0;
  EXPECT_THROW(SyntheticSequence{o}, ConfigError);
  o = SynthOptions{};
  o.supersample = 0;
  EXPECT_THROW(SyntheticSequence{o}, ConfigError);
  EXPECT_THROW(SynthPreset("huge"), ConfigError);
  EXPECT_EQ(SynthPreset("small").width, 640);
}

TEST(SynthFaults, SpecParsesRoundTripsAndRefusesBadEntries) {
  using synth::FaultKind;
  const auto f = synth::ParseFrameFaults("black@4,freeze@6-8,exposure@10-11,blur@3,corrupt@12", 20);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[1].kind, FaultKind::kFreeze);
  EXPECT_EQ(f[1].first, 6);
  EXPECT_EQ(f[1].last, 8);
  EXPECT_EQ(synth::FrameFaultsSpec(f), "black@4,freeze@6-8,exposure@10-11,blur@3,corrupt@12");
  EXPECT_TRUE(synth::HasFault(f, FaultKind::kFreeze, 8));
  EXPECT_FALSE(synth::HasFault(f, FaultKind::kFreeze, 9));
  EXPECT_TRUE(synth::ParseFrameFaults("", 20).empty());
  for (const char* bad : {"smoke@3", "black", "black@", "black@x", "black@3-2", "black@20",
                          "freeze@0-2", "black@-1", "black@3,"}) {
    EXPECT_THROW(synth::ParseFrameFaults(bad, 20), ConfigError) << bad;
  }
}

TEST(SynthFaults, EachFaultDoesWhatItSays) {
  SynthOptions clean = Small(12, 4);
  clean.moving_objects = 0;  // a frozen frame then shows exactly what the frame before showed
  clean.brightness_changes = false;
  SynthOptions faulty = clean;
  faulty.faults = "black@2,freeze@4-6,exposure@8,blur@9";
  const SyntheticSequence a(clean), b(faulty);
  ASSERT_EQ(b.size(), 12u);
  // Black: no light, the geometry (depth) unchanged.
  const SynthFrame black = b.Render(2);
  EXPECT_EQ(cv::countNonZero(black.image.reshape(1)), 0);
  EXPECT_EQ(cv::norm(black.depth_m, a.Render(2).depth_m, cv::NORM_INF), 0.0);
  // Freeze: frames 4..6 stand where frame 3 stood, then the path goes on from there.
  for (size_t t = 4; t <= 6; ++t) EXPECT_TRUE(b.WorldFromCam(t).isApprox(a.WorldFromCam(3)));
  EXPECT_TRUE(b.WorldFromCam(7).isApprox(a.WorldFromCam(4)));
  EXPECT_TRUE(b.WorldFromCam(11).isApprox(a.WorldFromCam(8)));
  EXPECT_EQ(b.GroundTruth().world_from_cam.size(), 12u);
  EXPECT_EQ(cv::norm(b.Render(5).image, b.Render(3).image, cv::NORM_INF), 0.0);
  // Exposure: gain and bias doubled on that frame only, the image brighter.
  EXPECT_DOUBLE_EQ(b.Gain(8), 2 * a.Gain(8));  // exposure follows the clock, not the path
  EXPECT_DOUBLE_EQ(b.Bias(8), 2 * a.Bias(8));
  EXPECT_DOUBLE_EQ(b.Gain(7), a.Gain(7));
  EXPECT_GT(cv::mean(b.Render(8).image)[0], 1.4 * cv::mean(b.Render(7).image)[0]);
  // Blur: the same light spread along rows, so the mean stays and horizontal detail goes.
  const cv::Mat sharp = a.Render(6).image;    // path frame 6 ...
  const cv::Mat blurred = b.Render(9).image;  // ... is b's frame 9
  EXPECT_NEAR(cv::mean(blurred)[1], cv::mean(sharp)[1], 0.5);
  cv::Mat gs, gb;
  cv::Sobel(sharp, gs, CV_32F, 1, 0);
  cv::Sobel(blurred, gb, CV_32F, 1, 0);
  EXPECT_LT(cv::norm(gb, cv::NORM_L1), 0.8 * cv::norm(gs, cv::NORM_L1));  // measured 0.72
}

TEST(SynthFaults, CorruptFramesAreCutOnDiskAndTheSpecIsKept) {
  testing::TempDir dir;
  SynthOptions o = Small(6, 5);
  o.faults = "corrupt@3";
  WriteKittiSequence(SyntheticSequence(o), dir.path());
  const auto seq = dir / "sequences" / "00";
  EXPECT_NO_THROW(ReadColourImage(seq / "image_2" / "000002.png"));
  EXPECT_THROW(ReadColourImage(seq / "image_2" / "000003.png"), IoError);
  EXPECT_THROW(ReadColourImage(seq / "image_0" / "000003.png"), IoError);
  EXPECT_EQ(ReadSynthOptions(seq / "synth.json").faults, "corrupt@3");
  // A hand-edited, broken spec in synth.json names the file.
  std::string json = Slurp(seq / "synth.json");
  json.replace(json.find("corrupt@3"), 9, "corrupt@9");
  std::ofstream(seq / "synth.json") << json;
  try {
    ReadSynthOptions(seq / "synth.json");
    ADD_FAILURE() << "a fault beyond the last frame was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("synth.json"), std::string::npos) << e.what();
  }
}

TEST(SynthLooks, SameWorldOtherLightPaletteOrCamera) {
  EXPECT_THROW(synth::LookByName("sunset"), ConfigError);
  SynthOptions base = Small(3, 7);
  base.moving_objects = 0;
  const SynthFrame d = SyntheticSequence(base).Render(0);
  for (const char* name : {"overcast", "low-sun", "autumn"}) {
    SynthOptions o = base;
    o.look = name;
    const SynthFrame f = SyntheticSequence(o).Render(0);
    // The same geometry, another appearance.
    EXPECT_EQ(cv::norm(f.depth_m, d.depth_m, cv::NORM_INF), 0.0) << name;
    cv::Mat diff;
    cv::absdiff(f.image, d.image, diff);
    EXPECT_GT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 15.0) << name;
  }
  // Low sun: direct light blocked by what stands toward the sun. Traced with and without the
  // shadows: a share of the ground lies in shadows (only darker, never brighter), the sky not.
  const synth::CameraPath path(synth::PathOptions{3, 7});
  synth::Look sun = synth::LookByName("low-sun"), no_shadows = sun;
  no_shadows.shadows = false;
  const synth::StreetWorld lit(path, 7, 0, sun), flat(path, 7, 0, no_shadows);
  const auto view_lit = lit.ViewAt(path.WorldFromCam(0), 0);
  const auto view_flat = flat.ViewAt(path.WorldFromCam(0), 0);
  int ground = 0, shadowed = 0, brighter = 0;
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 80; ++c) {
      const Eigen::Vector3d dir((c - 40) / 40.0, 0.02 + r / 80.0, 1.0);
      const auto a = lit.Trace(view_lit, dir, 1e-3), b = flat.Trace(view_flat, dir, 1e-3);
      if (a.sky) continue;
      ++ground;
      shadowed += a.colour.sum() < b.colour.sum() - 1e-6f ? 1 : 0;
      brighter += a.colour.sum() > b.colour.sum() + 1e-6f ? 1 : 0;
    }
  }
  EXPECT_GT(shadowed, ground / 20) << shadowed << " of " << ground;
  EXPECT_EQ(brighter, 0);
  // The tall camera: frame 0 is level, so a road pixel below the horizon at row v has depth
  // h fy / (v - cy): the height and the focal length both show in the exact depth.
  SynthOptions tall = base;
  tall.look = "tall-camera";
  const SyntheticSequence st(tall), sd(base);
  EXPECT_NEAR(st.camera().fx, 0.75 * sd.camera().fx, 1e-9);
  const int v = base.height - 1, u = base.width / 2;
  const double zd = sd.Cast(0, u, v).depth_m, zt = st.Cast(0, u, v).depth_m;
  EXPECT_NEAR(zd, 1.65 * sd.camera().fy / (v - sd.camera().cy), 1e-6 * zd);
  EXPECT_NEAR(zt, 2.2 * st.camera().fy / (v - st.camera().cy), 1e-6 * zt);
  testing::TempDir dir;
  WriteKittiSequence(st, dir.path());
  const SynthOptions back = ReadSynthOptions(dir / "sequences/00/synth.json");
  EXPECT_EQ(back.look, "tall-camera");
  EXPECT_NE(Slurp(dir / "sequences/00/synth.json").find("\"camera_height_m\": 2.2"),
            std::string::npos);
}

TEST(SynthLooks, SuburbLaysOutAnotherStreetWithTrees) {
  // The sphere test by hand: a crown of radius 2 at 10 m ahead is entered at 8 m; a direction
  // twice as long halves t; a ray 3 m to the side misses; from inside or behind, no hit.
  synth::Sphere s;
  s.centre = Eigen::Vector3d(0, 0, 10);
  s.radius = 2.0;
  double t = 0.0;
  ASSERT_TRUE(synth::IntersectSphere(s, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1), &t));
  EXPECT_NEAR(t, 8.0, 1e-12);
  ASSERT_TRUE(synth::IntersectSphere(s, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2), &t));
  EXPECT_NEAR(t, 4.0, 1e-12);
  // Off axis by 1 m: enters where x = 1, z = 10 - sqrt(3).
  ASSERT_TRUE(synth::IntersectSphere(s, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1), &t));
  EXPECT_NEAR(t, 10.0 - std::sqrt(3.0), 1e-12);
  EXPECT_FALSE(synth::IntersectSphere(s, Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(0, 0, 1), &t));
  EXPECT_FALSE(synth::IntersectSphere(s, Eigen::Vector3d(0, 0, 9), Eigen::Vector3d(0, 0, 1), &t));
  EXPECT_FALSE(synth::IntersectSphere(s, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -1), &t));

  // The suburb is another layout of the same path: trees (trunks and crowns) and hedges, the
  // houses farther back than the town's facades (7-9.5 m); the town has no crowns.
  const synth::CameraPath path(synth::PathOptions{3, 7});
  const synth::StreetWorld town(path, 7, 0), suburb(path, 7, 0, synth::LookByName("suburb"));
  EXPECT_TRUE(town.spheres().empty());
  ASSERT_GT(suburb.spheres().size(), 10u);
  int hedges = 0, houses = 0;
  for (const synth::Box& b : suburb.static_boxes()) {
    hedges += b.material == synth::Material::kLeaves ? 1 : 0;
    if (b.material == synth::Material::kBrick || b.material == synth::Material::kPlaster) {
      ++houses;
      double s_m = 0.0, lateral = 0.0;
      const Eigen::Vector3d near_side = b.centre - b.ToWorld(Eigen::Vector3d(b.half.x(), 0, 0));
      const Eigen::Vector3d far_side = b.centre + b.ToWorld(Eigen::Vector3d(b.half.x(), 0, 0));
      suburb.RoadCoordinates(b.centre.x(), b.centre.z(), &s_m, &lateral);
      if (!std::isfinite(lateral)) continue;  // beyond the road grid's reach: not checked
      const double a = std::fabs(lateral) - b.half.x();  // the facade's distance to the road
      EXPECT_GT(a, 9.0) << near_side.transpose() << " / " << far_side.transpose();
    }
  }
  EXPECT_GT(hedges, 0);
  EXPECT_GT(houses, 0);
  // A ray from the first frame's camera to a crown's centre in view is exact: it stops at the
  // crown's surface, distance - radius along the ray, unless something nearer stands between.
  const auto& pose = path.WorldFromCam(0);
  const auto view = suburb.ViewAt(pose, 0);
  ASSERT_FALSE(view.spheres.empty());
  int exact = 0;
  for (const synth::Sphere& crown : view.spheres) {
    const Eigen::Vector3d d = (crown.centre - view.origin).normalized();
    const synth::RayHit hit = suburb.Trace(view, d, 1e-3);
    ASSERT_FALSE(hit.sky);
    const double expected = (crown.centre - view.origin).norm() - crown.radius;
    EXPECT_LE(hit.t, expected + 1e-9);  // never behind the crown's surface
    exact += std::fabs(hit.t - expected) < 1e-9 ? 1 : 0;
  }
  EXPECT_GT(exact, 0);
  // And the rendered frame's exact depth differs from the town's (another geometry).
  SynthOptions base = Small(3, 7);
  base.moving_objects = 0;
  SynthOptions o = base;
  o.look = "suburb";
  const SynthFrame d = SyntheticSequence(base).Render(0), f = SyntheticSequence(o).Render(0);
  EXPECT_GT(cv::norm(f.depth_m, d.depth_m, cv::NORM_L1) / f.depth_m.total(), 0.5);
}

TEST(SynthLooks, SummerDapplesTheRoadUnderTallerTrees) {
  // The summer keeps the suburb's layout: the same boxes where they were, the crowns 1.6x as
  // large, their lowest leaves over 1.8 m up (the camera, at 1.65 m, passes under them).
  const synth::CameraPath path(synth::PathOptions{3, 7});
  const synth::StreetWorld suburb(path, 7, 0, synth::LookByName("suburb")),
      summer(path, 7, 0, synth::LookByName("summer"));
  ASSERT_EQ(summer.static_boxes().size(), suburb.static_boxes().size());
  for (size_t i = 0; i < summer.static_boxes().size(); ++i) {
    EXPECT_EQ((summer.static_boxes()[i].centre - suburb.static_boxes()[i].centre).norm(), 0.0);
  }
  ASSERT_EQ(summer.spheres().size(), suburb.spheres().size());
  for (size_t i = 0; i < summer.spheres().size(); ++i) {
    EXPECT_NEAR(summer.spheres()[i].radius, 1.6 * suburb.spheres()[i].radius, 1e-12);
    const synth::Sphere& c = summer.spheres()[i];
    EXPECT_GT(summer.ground_y() - (c.centre.y() + c.radius), 1.8) << i;
  }
  // The sun and the road are drawn for each world: elevation 35-60 deg, road 0.30-0.60; two
  // worlds differ, the suburb keeps the default's.
  const synth::StreetWorld other(path, 8, 0, synth::LookByName("summer"));
  for (const synth::StreetWorld* w : {&summer, &other}) {
    const Eigen::Vector3d& sun = w->look().sun;
    EXPECT_NEAR(sun.norm(), 1.0, 1e-12);
    const double elevation = std::asin(-sun.y()) * 180.0 / M_PI;
    EXPECT_GE(elevation, 35.0);
    EXPECT_LE(elevation, 60.0);
    EXPECT_GE(w->road_brightness(), 0.30f);
    EXPECT_LE(w->road_brightness(), 0.60f);
  }
  EXPECT_GT((summer.look().sun - other.look().sun).norm(), 1e-3);
  EXPECT_NE(summer.road_brightness(), other.road_brightness());
  EXPECT_EQ(suburb.road_brightness(), 0.30f);
  EXPECT_EQ((suburb.look().sun - synth::Look().sun).norm(), 0.0);
  // Dappled: the same world (the same sun and road, drawn from the same seed) traced with
  // solid crowns, and with no shadows. A crown's gaps only let light through, so no pixel is
  // darker with them and some are brighter; with the gaps the ground still lies partly in
  // shadow.
  synth::Look solid = synth::LookByName("summer"), unlit = solid;
  solid.dappled = false;
  unlit.shadows = false;
  const synth::StreetWorld solid_world(path, 7, 0, solid), unlit_world(path, 7, 0, unlit);
  const auto& pose = path.WorldFromCam(0);
  const auto v_dapple = summer.ViewAt(pose, 0), v_solid = solid_world.ViewAt(pose, 0),
             v_unlit = unlit_world.ViewAt(pose, 0);
  int ground = 0, darker = 0, brighter = 0, shadowed = 0;
  for (int r = 0; r < 60; ++r) {
    for (int c = 0; c < 120; ++c) {
      const Eigen::Vector3d dir((c - 60) / 60.0, 0.02 + r / 120.0, 1.0);
      const auto a = summer.Trace(v_dapple, dir, 1e-3);
      if (a.sky) continue;
      ++ground;
      const auto b = solid_world.Trace(v_solid, dir, 1e-3);
      const auto u = unlit_world.Trace(v_unlit, dir, 1e-3);
      darker += a.colour.sum() < b.colour.sum() - 1e-6f ? 1 : 0;
      brighter += a.colour.sum() > b.colour.sum() + 1e-6f ? 1 : 0;
      shadowed += a.colour.sum() < u.colour.sum() - 1e-6f ? 1 : 0;
    }
  }
  EXPECT_EQ(darker, 0);
  EXPECT_GT(brighter, ground / 100) << brighter << " of " << ground;
  EXPECT_GT(shadowed, ground / 20) << shadowed << " of " << ground;
}

}  // namespace
}  // namespace devo
