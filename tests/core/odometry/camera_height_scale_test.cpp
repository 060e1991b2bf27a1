#include "core/odometry/camera_height_scale.h"

#include <gtest/gtest.h>

#include "core/synth/synthetic_sequence.h"

namespace devo {
namespace {

GroundPlane Plane(double height) {
  GroundPlane p;
  p.found = true;
  p.height = height;
  p.inliers = p.points = 100;
  return p;
}

TEST(CameraHeightScale, CausalMedianForTheMapSmoothedScalesForTheTrajectory) {
  CameraHeightOptions o;
  o.height_m = 1.5;
  CameraHeightScale s(o);
  EXPECT_DOUBLE_EQ(s.current(), 1.0);  // nothing yet: the model's scale
  GroundPlane none;
  none.reason = "no road";
  EXPECT_DOUBLE_EQ(s.Add(0, none), 1.0);
  EXPECT_DOUBLE_EQ(s.Add(1, Plane(0.5)), 3.0);   // ratios {3}
  EXPECT_DOUBLE_EQ(s.Add(2, Plane(1.0)), 2.25);  // {3, 1.5}: the mean of the middle two
  EXPECT_DOUBLE_EQ(s.Add(3, Plane(0.3)), 3.0);   // {3, 1.5, 5}
  EXPECT_DOUBLE_EQ(s.Add(4, none), 3.0);         // unchanged without a plane
  EXPECT_DOUBLE_EQ(s.Add(5, Plane(1.5)), 2.25);  // {3, 1.5, 5, 1}
  ASSERT_EQ(s.estimates().size(), 6u);
  EXPECT_FALSE(s.estimates()[4].found);
  EXPECT_EQ(s.estimates()[4].reason, "no road");
  EXPECT_DOUBLE_EQ(s.estimates()[3].ratio, 5.0);
  // window 0: one scale for the whole trajectory, the median of every ratio.
  for (double v : s.Smoothed()) EXPECT_DOUBLE_EQ(v, 2.25);
  // window 3: the three ratios centred on each keyframe ({3, 1.5, 5} at the start, {1.5, 5, 1}
  // at the end).
  o.window = 3;
  CameraHeightScale w(o);
  w.Restore(s.estimates());
  EXPECT_DOUBLE_EQ(w.current(), 2.25);
  const std::vector<double> sm = w.Smoothed();
  ASSERT_EQ(sm.size(), 6u);
  EXPECT_DOUBLE_EQ(sm[0], 3.0);
  EXPECT_DOUBLE_EQ(sm[5], 1.5);
  EXPECT_DOUBLE_EQ(w.Add(6, Plane(0.5)), s.Add(6, Plane(0.5)));
}

TEST(CameraHeightScale, TheGeneratorsExactDepthGivesItsCameraHeight) {
  // A rendered synthetic street (camera 1.65 m above the road), its exact depth scaled by 1/2.5
  // as a network of unknown scale would see it: the plane of the lower image is 0.66 m away.
  SynthOptions o;
  o.frames = 12;
  o.seed = 5;
  o.width = 320;
  o.height = 96;
  o.supersample = 1;
  o.moving_objects = 0;
  const SyntheticSequence seq(o);
  for (size_t f : {0u, 6u, 11u}) {
    const SynthFrame frame = seq.Render(f);
    const cv::Mat depth = frame.depth_m / 2.5;
    const GroundPlane p = FitGroundPlaneToDepth(depth, cv::Mat(), seq.camera());
    ASSERT_TRUE(p.found) << "frame " << f << ": " << p.reason;
    EXPECT_NEAR(p.height * 2.5, 1.65, 0.03) << "frame " << f;
    EXPECT_LT(p.tilt_deg, 3.0);
  }
}

}  // namespace
}  // namespace devo
