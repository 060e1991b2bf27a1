// The epipolar depth search against exact geometry: a keyframe whose depth prior is 30 % too
// far, searched in the frame before it, finds the true inverse depths; a flat target moves
// nothing.
#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "core/refine/epipolar_search.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

using testing::GreyF;

struct Pair {
  std::shared_ptr<KeyframeData> host;  // frame 1, its depth prior 30 % too far
  std::vector<PyramidLevel> target;    // frame 0
  cv::Mat target_grey, host_depth;
  Pose target_from_host;
  double a_h = 1, b_h = 0, a_t = 1, b_t = 0;  // the frames' exposures (I = a R + b)
};

Pair MakePair(uint64_t seed) {
  const SyntheticSequence seq(testing::StaticStreet(seed, 2));
  const SynthFrame a = seq.Render(0), b = seq.Render(1);
  Pair p;
  const cv::Mat far = 1.3 * b.depth_m;
  p.host = BuildKeyframeData(GreyF(b.image), far, 0.3 * far, seq.camera(), 1, PointOptions());
  p.target_grey = GreyF(a.image);
  p.target = BuildPyramid(p.target_grey, seq.camera(), 1);
  p.host_depth = b.depth_m;
  p.target_from_host = InverseRigid(a.world_from_cam) * b.world_from_cam;
  p.a_h = b.gain;
  p.b_h = 255 * b.bias;
  p.a_t = a.gain;
  p.b_t = 255 * a.bias;
  return p;
}

// The relative errors of the inverse depths of the points that moved (against the exact
// depth), sorted.
std::vector<double> MovedErrors(const KeyframeData& kf, const std::vector<DirectPoint>& before,
                                const cv::Mat& depth) {
  std::vector<double> out;
  for (size_t i = 0; i < kf.points.size(); ++i) {
    const auto& q = kf.points[i];
    if (q.rho == before[i].rho) continue;
    const double d = depth.at<float>(static_cast<int>(q.v), static_cast<int>(q.u));
    out.push_back(std::abs(q.rho * d - 1.0));
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(EpipolarSearch, FindsTheTrueDepthsBehindAWrongPrior) {
  Pair p = MakePair(51);
  const auto before = p.host->points;  // every one 23 % off (1 / 1.3)
  const EpipolarStats st =
      SearchPointDepths(p.host.get(), p.a_h, p.b_h, p.target[0], p.a_t, p.b_t, p.target_from_host);
  // Lines near the epipole (the image centre: forward motion) are too short to search.
  EXPECT_GT(st.searched, static_cast<int>(before.size()) / 3);
  EXPECT_LT(st.searched, static_cast<int>(before.size()));
  EXPECT_EQ(st.moved + st.ambiguous, st.searched);
  const auto moved = MovedErrors(*p.host, before, p.host_depth);
  ASSERT_EQ(static_cast<int>(moved.size()), st.moved);
  ASSERT_GT(st.moved, st.searched / 3);
  EXPECT_LT(moved[moved.size() / 2], 0.03);       // from 0.23
  EXPECT_LT(moved[moved.size() * 7 / 10], 0.06);  // most of them
  // The priors stay the network's.
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(p.host->points[i].rho_prior, before[i].rho_prior);
  }
}

TEST(EpipolarSearch, TheExposureModelCarriesABrighterTarget) {
  Pair p = MakePair(52);
  const auto before = p.host->points;
  // The target 20 % brighter plus 5 grey levels: I_t' = 1.2 I_t + 5.
  const cv::Mat bright = 1.2 * p.target_grey + 5.0;
  const auto target = BuildPyramid(bright, p.target[0].camera, 1);
  const EpipolarStats st = SearchPointDepths(p.host.get(), p.a_h, p.b_h, target[0], 1.2 * p.a_t,
                                             1.2 * p.b_t + 5, p.target_from_host);
  ASSERT_GT(st.moved, st.searched / 3);
  const auto moved = MovedErrors(*p.host, before, p.host_depth);
  EXPECT_LT(moved[moved.size() / 2], 0.03);
  // Without the exposure model the same search matches fewer points.
  Pair q = MakePair(52);
  const EpipolarStats wrong =
      SearchPointDepths(q.host.get(), q.a_h, q.b_h, target[0], q.a_t, q.b_t, q.target_from_host);
  EXPECT_LT(wrong.moved, st.moved);
}

TEST(EpipolarSearch, AFlatTargetMovesNothing) {
  Pair p = MakePair(53);
  const cv::Mat flat(p.target_grey.size(), CV_32F, cv::Scalar(128));
  const auto target = BuildPyramid(flat, p.target[0].camera, 1);
  const auto rho = p.host->points;
  const EpipolarStats st =
      SearchPointDepths(p.host.get(), 1, 0, target[0], 1, 0, p.target_from_host);
  EXPECT_EQ(st.moved, 0);
  for (size_t i = 0; i < rho.size(); ++i) EXPECT_EQ(p.host->points[i].rho, rho[i].rho);
}

}  // namespace
}  // namespace devo
