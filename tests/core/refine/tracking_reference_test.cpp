// The tracking reference (the window's points moved into the newest keyframe) against exact
// geometry: its points sit at the newest frame's true depth, it holds more points than the
// newest keyframe alone, a frame tracked against it finds its true pose, and points hidden in
// the newest keyframe are left out.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <opencv2/imgproc.hpp>

#include "core/refine/frame_tracker.h"
#include "core/refine/tracking_reference.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

using testing::GreyF;

struct Scene {
  std::vector<SynthFrame> frames;
  std::vector<std::shared_ptr<KeyframeData>> keyframes;
  PinholeCamera camera;
};

Scene MakeScene(uint64_t seed, size_t n) {
  const SyntheticSequence seq(testing::StaticStreet(seed, n));
  Scene s;
  s.camera = seq.camera();
  for (size_t i = 0; i < n; ++i) {
    s.frames.push_back(seq.Render(i));
    const SynthFrame& f = s.frames.back();
    s.keyframes.push_back(BuildKeyframeData(GreyF(f.image), f.depth_m, 0.01 * f.depth_m,
                                            seq.camera(), 3, PointOptions()));
  }
  return s;
}

std::vector<ReferenceKeyframe> Window(const Scene& s, size_t count) {
  std::vector<ReferenceKeyframe> w;
  for (size_t i = 0; i < count; ++i)
    w.push_back({s.keyframes[i].get(), s.frames[i].world_from_cam});
  return w;
}

TEST(TrackingReference, OlderPointsLandAtTheNewestFramesTrueDepth) {
  const Scene s = MakeScene(41, 3);
  const auto ref = BuildTrackingReference(Window(s, 3), s.camera, 12);
  const size_t own = s.keyframes[2]->points.size();
  EXPECT_GT(ref->points.size(), own + own / 4) << "the older keyframes add points";
  EXPECT_EQ(ref->pyramid[0].igg.data, s.keyframes[2]->pyramid[0].igg.data) << "shared images";
  // Each point's inverse depth against the newest frame's exact depth at its pixel (away from
  // depth edges: the median, and most points within 2 %).
  const cv::Mat& depth = s.frames[2].depth_m;
  std::vector<double> rel;
  for (const auto& p : ref->points) {
    const double d =
        depth.at<float>(static_cast<int>(std::lround(p.v)), static_cast<int>(std::lround(p.u)));
    if (d <= 0) continue;
    rel.push_back(std::abs(1.0 / p.rho - d) / d);
    EXPECT_NEAR(p.rho_prior, p.rho, 1e-9 * p.rho) << "exact depth: the prior is the estimate";
    EXPECT_GT(p.sigma_rho, 0);
  }
  ASSERT_GT(rel.size(), own);
  std::sort(rel.begin(), rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.005);
  EXPECT_LT(rel[rel.size() * 8 / 10], 0.02);
  // Its pattern is read from the newest image, one point per 12 x 12 block.
  std::set<std::pair<int, int>> cells;
  for (const auto& p : ref->points) {
    EXPECT_TRUE(cells.insert({static_cast<int>(p.u) / 12, static_cast<int>(p.v) / 12}).second);
    float g[3];
    ASSERT_TRUE(SampleBilinear3(ref->pyramid[0].igg, p.u, p.v, g));
    EXPECT_FLOAT_EQ(p.values[4], g[0]);  // the pattern's centre
  }
}

TEST(TrackingReference, AFrameTrackedAgainstItFindsItsTruePose) {
  const Scene s = MakeScene(42, 4);
  const auto ref = BuildTrackingReference(Window(s, 3), s.camera, 12);
  const Pose truth = InverseRigid(s.frames[2].world_from_cam) * s.frames[3].world_from_cam;
  Pose guess = truth;
  guess.topRightCorner<3, 1>() += Eigen::Vector3d(0.04, -0.03, 0.12);
  TrackOptions o;
  o.search_deg = 0;
  const auto frame = BuildPyramid(GreyF(s.frames[3].image), s.camera, 3);
  const TrackResult r = MakeCeresTracker(o)->Track(*ref, 1, 0, frame, guess, 1, 0);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.points, static_cast<int>(s.keyframes[2]->points.size()));
  const Pose e = InverseRigid(truth) * r.keyframe_from_frame;
  const double shift = e.topRightCorner<3, 1>().norm();
  EXPECT_LT(shift, 0.01);
  EXPECT_LT(RotationAngleRad(e.topLeftCorner<3, 3>()) * 180 / M_PI, 0.03);
}

TEST(TrackingReference, TheNearestPointTakesABlock) {
  // Two keyframes at the same pose, the older one's points twice as near: every block both
  // reach holds the older (nearer) point, at its depth.
  const Scene s = MakeScene(43, 1);
  KeyframeData near = *s.keyframes[0];
  for (auto& p : near.points) p.rho *= 2;
  const std::vector<ReferenceKeyframe> w{{&near, s.frames[0].world_from_cam},
                                         {s.keyframes[0].get(), s.frames[0].world_from_cam}};
  const auto ref = BuildTrackingReference(w, s.camera, 4);
  ASSERT_EQ(ref->points.size(), s.keyframes[0]->points.size());
  for (size_t i = 0; i < ref->points.size(); ++i) {
    EXPECT_NEAR(ref->points[i].rho, near.points[i].rho, 1e-9 * near.points[i].rho);
  }
}

TEST(TrackingReference, PointsHiddenInTheNewestKeyframeAreLeftOut) {
  // Two keyframes at the same pose, the newest one's depth map made nearer by a third in its
  // left half (something in front there): with the occlusion test the older keyframe's points
  // stay only where the depths agree; without it, everywhere.
  const Scene s = MakeScene(44, 1);
  KeyframeData newest = *s.keyframes[0];
  newest.points.clear();  // only the older keyframe's points reach the reference
  newest.depth_m = s.keyframes[0]->depth_m.clone();
  const int half = newest.depth_m.cols / 2;
  newest.depth_m.colRange(0, half) *= 2.0 / 3.0;  // (1 - 2/3) / (1 + 2/3) = 0.2 > 0.15
  const std::vector<ReferenceKeyframe> w{{s.keyframes[0].get(), s.frames[0].world_from_cam},
                                         {&newest, s.frames[0].world_from_cam}};
  const auto all = BuildTrackingReference(w, s.camera, 4);
  const auto visible = BuildTrackingReference(w, s.camera, 4, 0.15);
  ASSERT_EQ(all->points.size(), s.keyframes[0]->points.size());
  size_t right = 0;
  for (const auto& p : s.keyframes[0]->points) {
    // Pixels whose rounding reads the right half, with depth there (the test reads depth > 0).
    const int u = static_cast<int>(std::lround(p.u)), v = static_cast<int>(std::lround(p.v));
    if (u >= half && s.keyframes[0]->depth_m.at<float>(v, u) > 0) ++right;
  }
  ASSERT_GT(right, 20u);
  ASSERT_LT(right, all->points.size() - 20) << "points on both sides";
  EXPECT_EQ(visible->points.size(), right);
  for (const auto& p : visible->points) EXPECT_GE(std::lround(p.u), half);
  // The newest keyframe's own points are never tested (their depth is the one refined).
  KeyframeData own = newest;
  own.points = s.keyframes[0]->points;
  const auto self = BuildTrackingReference({{&own, s.frames[0].world_from_cam}}, s.camera, 4, 0.15);
  EXPECT_EQ(self->points.size(), own.points.size());
}

}  // namespace
}  // namespace devo
