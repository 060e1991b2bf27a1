// Online adaptation (core/train/online_adapter.h) through its interface and the inference
// model it changes: updates change the networks only at swap frames, a swap keeps the metric
// depth of the newest frame (the scale anchor, checked against the model's own predictions
// before and after), the result is a function of the frames alone, and a saved state
// continues exactly.
#include "core/train/online_adapter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/error.h"
#include "core/net/depth_pose_model.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/temp_dir.h"

namespace devo::train {
namespace {
namespace fs = std::filesystem;

class OnlineAdapterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ModelSpec spec;
    spec.height = 64;
    spec.width = 96;
    spec.planes = 8;
    spec.min_depth_m = 1.0;
    spec.softplus_density = true;
    DepthPoseModel::CreateUntrained(dir_ / "model", spec, 5);
    SynthOptions o;
    o.frames = 18;
    o.seed = 4;
    o.width = 96;
    o.height = 64;
    o.supersample = 1;
    const SyntheticSequence seq(o);
    camera_ = seq.camera();
    for (size_t i = 0; i < seq.size(); ++i) frames_.push_back(seq.Render(i).image);
    options_.mode = "online";
    options_.every_frames = 4;
    options_.batch_size = 2;
    options_.lr = 1e-3;  // large: one step must move the depth visibly
    options_.nice = 0;   // a test beside others: no lower priority
  }
  DepthPoseModel Load() const { return DepthPoseModel::Load(dir_ / "model", {1, true}); }
  // Feeds frames [from, to) as the run does: AddFrame, then AfterFrame.
  void Feed(OnlineAdapter& a, size_t from, size_t to) const {
    for (size_t i = from; i < to; ++i) {
      a.AddFrame(i, frames_[i]);
      a.AfterFrame(i + 1);
    }
  }
  static cv::Mat Depth(const DepthPoseModel& m, const cv::Mat& bgr, const PinholeCamera& c) {
    return m.PredictDepth(bgr, c).depth_m;
  }
  static double MedianRatio(const cv::Mat& num, const cv::Mat& den) {
    std::vector<float> r;
    for (int y = 0; y < num.rows; ++y)
      for (int x = 0; x < num.cols; ++x) r.push_back(num.at<float>(y, x) / den.at<float>(y, x));
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    return r[r.size() / 2];
  }
  static double MaxRelativeChange(const cv::Mat& a, const cv::Mat& b) {
    cv::Mat rel = cv::abs(a / b - 1.0);
    double mx = 0;
    cv::minMaxLoc(rel, nullptr, &mx);
    return mx;
  }
  testing::TempDir dir_;
  PinholeCamera camera_;
  std::vector<cv::Mat> frames_;
  OnlineAdaptOptions options_;
};

TEST_F(OnlineAdapterTest, WeightsChangeOnlyAtSwapFramesAndKeepTheNewestFramesMetricDepth) {
  DepthPoseModel model = Load();
  const double scale0 = model.metres_per_unit();
  OnlineAdapter adapter(dir_ / "model", options_, camera_, &model);
  const cv::Mat probe = frames_[3];  // the newest frame of the update started after frame 4
  const cv::Mat d0 = Depth(model, probe, camera_);
  Feed(adapter, 0, 4);  // update 1 starts on frames 0-3
  adapter.Wait();       // done, but not swapped in before frame 8
  EXPECT_EQ(cv::norm(Depth(model, probe, camera_), d0, cv::NORM_INF), 0.0);
  Feed(adapter, 4, 7);
  EXPECT_EQ(cv::norm(Depth(model, probe, camera_), d0, cv::NORM_INF), 0.0);
  Feed(adapter, 7, 8);  // frame 8: the swap
  const OnlineAdaptStats s = adapter.stats();
  EXPECT_EQ(s.updates, 2);  // the second started at the swap
  EXPECT_EQ(s.swaps, 1);
  EXPECT_EQ(s.steps, 1);
  const cv::Mat d1 = Depth(model, probe, camera_);
  EXPECT_GT(MaxRelativeChange(d1, d0), 1e-3) << "the update did not change the depth network";
  // The anchor: the new weights' metric depth of the update's newest frame has the old one's
  // median scale (computed here from the inference model's own predictions).
  EXPECT_NEAR(MedianRatio(d1, d0), 1.0, 5e-3);
  EXPECT_NE(model.metres_per_unit(), scale0);
  EXPECT_NEAR(model.metres_per_unit() / scale0, s.scale_change, 1e-12);
}

TEST_F(OnlineAdapterTest, AnUpdateNoFrameWouldUseIsNotStarted) {
  // A 10-frame run, an update every 4 frames: the one started at frame 4 is swapped in at 8
  // and used by frames 8-9; one started at 8 would be swapped in at 12, after the end, so it
  // does not start. Without the end (0) it does, and the weights the frames use are the same.
  DepthPoseModel bounded = Load();
  OnlineAdapter a(dir_ / "model", options_, camera_, &bounded, 10);
  Feed(a, 0, 10);
  a.Wait();
  EXPECT_EQ(a.stats().updates, 1);
  EXPECT_EQ(a.stats().swaps, 1);
  DepthPoseModel unbounded = Load();
  OnlineAdapter b(dir_ / "model", options_, camera_, &unbounded);
  Feed(b, 0, 10);
  b.Wait();
  EXPECT_EQ(b.stats().updates, 2);
  EXPECT_EQ(b.stats().swaps, 1);
  const cv::Mat probe = frames_[9];
  EXPECT_EQ(
      cv::norm(Depth(bounded, probe, camera_), Depth(unbounded, probe, camera_), cv::NORM_INF),
      0.0);
  EXPECT_EQ(bounded.metres_per_unit(), unbounded.metres_per_unit());
  // A swap frame at the very end is no use either: in 8 frames the update from frame 4 would
  // be swapped in after the last one, so none starts and the model keeps its weights.
  DepthPoseModel eight = Load();
  const cv::Mat d0 = Depth(eight, probe, camera_);
  OnlineAdapter c(dir_ / "model", options_, camera_, &eight, 8);
  Feed(c, 0, 8);
  c.Wait();
  EXPECT_EQ(c.stats().updates, 0);
  EXPECT_EQ(c.stats().swaps, 0);
  EXPECT_EQ(cv::norm(Depth(eight, probe, camera_), d0, cv::NORM_INF), 0.0);
}

TEST_F(OnlineAdapterTest, TheSameFramesGiveTheSameWeightsAndASavedStateContinuesExactly) {
  // Uninterrupted: all 18 frames (swaps at 8, 12 and 16: the last took an update made with
  // Adam's moments from before the stop).
  DepthPoseModel whole = Load();
  {
    OnlineAdapter a(dir_ / "model", options_, camera_, &whole);
    Feed(a, 0, 18);
    a.Wait();
    EXPECT_EQ(a.stats().swaps, 3);
  }
  // The same again, stopped after frame 10 (an update in flight, one swap done), saved,
  // and continued by a new adapter and model from the state.
  DepthPoseModel again = Load();
  std::string state;
  {
    OnlineAdapter a(dir_ / "model", options_, camera_, &again, 0, dir_ / "state");
    Feed(a, 0, 10);
    state = a.SaveState();  // the update started at frame 8 is in flight: not waited for
  }
  DepthPoseModel resumed = Load();
  OnlineAdapter b(dir_ / "model", options_, camera_, &resumed, 0, dir_ / "state");
  b.RestoreState(state, [&](size_t i) { return frames_.at(i); });
  EXPECT_EQ(b.stats().swaps, 1);
  Feed(b, 10, 18);
  b.Wait();
  EXPECT_EQ(b.stats().swaps, 3);
  const cv::Mat probe = frames_[17];
  const cv::Mat dw = Depth(whole, probe, camera_);
  EXPECT_EQ(cv::norm(Depth(resumed, probe, camera_), dw, cv::NORM_INF), 0.0);
  EXPECT_EQ(resumed.metres_per_unit(), whole.metres_per_unit());
  const MotionPrediction mw = whole.PredictMotion(frames_[16], frames_[17]);
  const MotionPrediction mr = resumed.PredictMotion(frames_[16], frames_[17]);
  EXPECT_EQ((mw.second_from_first - mr.second_from_first).norm(), 0.0);
  EXPECT_EQ(mw.a, mr.a);
}

TEST_F(OnlineAdapterTest, FramesWithGapsMakeNoTripletAndACorruptStateIsOneClearError) {
  DepthPoseModel model = Load();
  OnlineAdapter adapter(dir_ / "model", options_, camera_, &model);
  // Frames 0, 2, 4, 6: no three in a row, so no update can start.
  for (size_t i = 0; i < 8; i += 2) adapter.AddFrame(i, frames_[i]);
  adapter.AfterFrame(8);
  EXPECT_EQ(adapter.stats().updates, 0);
  // A corrupt or missing state file is one clear error naming it: after frame 9 the weights
  // in use are update 1's (swapped in at frame 8), Adam's state is after it.
  DepthPoseModel other = Load();
  const fs::path dir = dir_ / "s";
  OnlineAdapter b(dir_ / "model", options_, camera_, &other, 0, dir);
  Feed(b, 0, 9);
  const std::string state = b.SaveState();
  b.Wait();
  const auto restore = [&](const std::string& text) {
    DepthPoseModel third = Load();
    OnlineAdapter c(dir_ / "model", options_, camera_, &third, 0, dir);
    c.RestoreState(text, [&](size_t i) { return frames_.at(i); });
  };
  const std::string weights = (dir / "update_1.pt").string();
  const std::string adam = (dir / "optimizer_1.pt").string();
  ASSERT_TRUE(fs::exists(weights) && fs::exists(adam));
  fs::copy_file(weights, weights + ".good");
  { std::ofstream(weights, std::ios::trunc) << "not an archive"; }
  try {
    restore(state);
    FAIL() << "a corrupt update_1.pt was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(weights), std::string::npos) << e.what();
  }
  fs::rename(weights + ".good", weights);
  fs::remove(adam);
  try {
    restore(state);
    FAIL() << "a missing optimizer_1.pt was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(adam), std::string::npos) << e.what();
  }
  // A state of the earlier format (live.pt, train.pt) is refused, saying so.
  try {
    restore(R"({"metres_per_unit": 1.0, "pending": false, "buffer": []})");
    FAIL() << "a state of format 1 was accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("earlier devo"), std::string::npos) << e.what();
  }
}

TEST_F(OnlineAdapterTest, SavingKeepsTheFilesOfThisStateAndTheOneBeforeAndNoOthers) {
  // Updates start at frames 4, 8, 12 and 16 (ordinals 1-4); each writes update_K.pt and
  // optimizer_K.pt when it ends. A state names the weights in use and Adam's state: after
  // frame 9 update 1's, after 13 update 2's, after 17 update 3's.
  DepthPoseModel model = Load();
  const fs::path dir = dir_ / "prune";
  OnlineAdapter a(dir_ / "model", options_, camera_, &model, 0, dir);
  const auto files = [&] {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  };
  Feed(a, 0, 9);
  a.SaveState();
  Feed(a, 9, 13);
  a.Wait();
  a.SaveState();  // the state before still needs update 1's files
  EXPECT_EQ(files(), (std::vector<std::string>{"optimizer_1.pt", "optimizer_2.pt", "optimizer_3.pt",
                                               "update_1.pt", "update_2.pt", "update_3.pt"}));
  Feed(a, 13, 17);
  a.Wait();
  a.SaveState();  // update 1's are no state's now; update 4's are the worker's
  EXPECT_EQ(files(), (std::vector<std::string>{"optimizer_2.pt", "optimizer_3.pt", "optimizer_4.pt",
                                               "update_2.pt", "update_3.pt", "update_4.pt"}));
}

}  // namespace
}  // namespace devo::train
