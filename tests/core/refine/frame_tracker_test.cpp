// The frame tracker against exact geometry: a synthetic keyframe with its true depth, the
// next frame's pose guessed wrong, and the tracker must find the true relative pose.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "core/refine/frame_tracker.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

struct Pair {
  std::shared_ptr<KeyframeData> keyframe;
  std::vector<PyramidLevel> frame;
  Pose truth;  // keyframe_from_frame
};

using testing::GreyF;

Pair MakePair(uint64_t seed) {
  const SyntheticSequence seq(testing::StaticStreet(seed, 2));
  const SynthFrame a = seq.Render(0), b = seq.Render(1);
  Pair p;
  p.keyframe = BuildKeyframeData(GreyF(a.image), a.depth_m, 0.01 * a.depth_m, seq.camera(), 3,
                                 PointOptions());
  p.frame = BuildPyramid(GreyF(b.image), seq.camera(), 3);
  p.truth = InverseRigid(a.world_from_cam) * b.world_from_cam;
  return p;
}

Pose Turned(const Pose& p, double yaw_deg, const Eigen::Vector3d& shift) {
  Pose out = p;
  out.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      p.topLeftCorner<3, 3>();
  out.topRightCorner<3, 1>() += shift;
  return out;
}

void ExpectNear(const Pose& est, const Pose& truth, double t_m, double r_deg) {
  const Pose e = InverseRigid(truth) * est;
  const double shift = e.topRightCorner<3, 1>().norm();
  EXPECT_LT(shift, t_m);
  const double angle = RotationAngleRad(e.topLeftCorner<3, 3>()) * 180.0 / M_PI;
  EXPECT_LT(angle, r_deg);
}

TEST(FrameTracker, RecoversTheTrueMotionFromAWrongGuess) {
  const Pair p = MakePair(31);
  TrackOptions o;
  o.search_deg = 0;
  const Pose guess = Turned(p.truth, 0.8, Eigen::Vector3d(0.05, -0.03, 0.1));
  const Pose before = InverseRigid(p.truth) * guess;
  const double off = before.topRightCorner<3, 1>().norm();
  ASSERT_GT(off, 0.1);
  const TrackResult r = MakeCeresTracker(o)->Track(*p.keyframe, 1, 0, p.frame, guess, 1, 0);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.points, 100);
  EXPECT_GT(r.inlier_share, 0.8);
  ExpectNear(r.keyframe_from_frame, p.truth, 0.01, 0.03);
}

Pose Pitched(const Pose& p, double pitch_deg) {
  Pose out = p;
  out.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(pitch_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix() *
      p.topLeftCorner<3, 3>();
  return out;
}

TEST(FrameTracker, RotationHypothesesReachAMissedTurn) {
  // 3.6 deg of yaw and 0.7 deg of pitch off, between the search's 1-degree hypotheses and
  // beyond the basin of the pyramid alone: the search starts the solve near it and the solve
  // has to close the remaining fraction of a degree.
  const Pair p = MakePair(32);
  const Pose guess = Pitched(Turned(p.truth, 3.6, Eigen::Vector3d::Zero()), -0.7);
  TrackOptions without;
  without.search_deg = 0;
  const TrackResult a = MakeCeresTracker(without)->Track(*p.keyframe, 1, 0, p.frame, guess, 1, 0);
  const Pose ea = InverseRigid(p.truth) * a.keyframe_from_frame;
  const double missed = RotationAngleRad(ea.topLeftCorner<3, 3>()) * 180 / M_PI;
  ASSERT_GT(missed, 0.5) << "the plain solve reached it: not a test";
  TrackOptions with;
  with.search_deg = 5;
  const TrackResult b = MakeCeresTracker(with)->Track(*p.keyframe, 1, 0, p.frame, guess, 1, 0);
  ASSERT_TRUE(b.ok) << b.message;
  // The hypothesis taken is a grid point near the true offset, not the offset itself.
  EXPECT_NEAR(b.search_yaw_deg, -3.6, 1.0);
  EXPECT_NE(b.search_yaw_deg, 0.0);
  ExpectNear(b.keyframe_from_frame, p.truth, 0.01, 0.03);
}

TEST(FrameTracker, TheGuessWinsWhereTheSearchsStartEndsInAWrongMinimum) {
  // Half a metre sideways and 1.5 deg of yaw off: to the far points the sideways error looks
  // like a yaw, so on the coarsest level the +1 deg hypothesis is cheaper than the guess, and
  // its solve ends in a wrong minimum (the trap a real KITTI frame set: a run kept 1.4 deg
  // off), while the guess's own solve reaches the truth. The guess is solved too where the
  // search moved the start, and the clearly cheaper end is kept.
  for (uint64_t seed : {31u, 40u}) {
    const Pair p = MakePair(seed);
    const Pose guess = Turned(p.truth, -1.5, Eigen::Vector3d(0.5, 0, 0));
    TrackOptions without;
    without.search_deg = 0;
    const auto plain = MakeCeresTracker(without);
    const TrackResult from_guess = plain->Track(*p.keyframe, 1, 0, p.frame, guess, 1, 0);
    ExpectNear(from_guess.keyframe_from_frame, p.truth, 0.01, 0.03);
    const TrackResult from_hypothesis =
        plain->Track(*p.keyframe, 1, 0, p.frame, Turned(guess, 1.0, Eigen::Vector3d::Zero()), 1, 0);
    const Pose trapped = InverseRigid(p.truth) * from_hypothesis.keyframe_from_frame;
    const double trapped_m = trapped.topRightCorner<3, 1>().norm();
    ASSERT_GT(trapped_m, 0.3) << "no trap: not a test (seed " << seed << ")";
    ASSERT_GT(from_hypothesis.cost, 2 * from_guess.cost);
    TrackOptions with;
    with.search_deg = 4;
    const TrackResult r = MakeCeresTracker(with)->Track(*p.keyframe, 1, 0, p.frame, guess, 1, 0);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.search_yaw_deg, 0.0);  // the guess's end was kept
    EXPECT_NEAR(r.cost, from_guess.cost, 1e-9);
    ExpectNear(r.keyframe_from_frame, p.truth, 0.01, 0.03);
  }
}

TEST(FrameTracker, ATexturelessFrameFails) {
  const Pair p = MakePair(33);
  const cv::Mat flat(192, 640, CV_32F, cv::Scalar(128));
  const auto frame = BuildPyramid(flat, p.keyframe->pyramid[0].camera, 3);
  const TrackResult r =
      MakeCeresTracker(TrackOptions())->Track(*p.keyframe, 1, 0, frame, p.truth, 1, 0);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
}

}  // namespace
}  // namespace devo
