// The analysis scripts of tools/ (Python) on inputs whose answer is known by construction: a
// trajectory whose steps are turned and stretched by given amounts, a stereo pair with a known
// disparity, depth maps with a known ratio. Skipped where /usr/bin/python3 lacks NumPy/OpenCV.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/build_paths.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

namespace fs = std::filesystem;

bool HavePython(const char* modules) {
  const std::string cmd =
      std::string("/usr/bin/python3 -c 'import ") + modules + "' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

std::string RunTool(const std::string& args, int* status) {
  const std::string cmd =
      std::string("/usr/bin/python3 ") + testing::SourceDir() + "/tools/" + args;
  FILE* f = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (f != nullptr && std::fgets(buf, sizeof buf, f) != nullptr) out += buf;
  *status = f != nullptr ? pclose(f) : -1;
  return out;
}

std::vector<std::vector<std::string>> Lines(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::vector<std::string> w;
    std::string s;
    while (words >> s) w.push_back(s);
    out.push_back(w);
  }
  return out;
}

void WritePoses(const fs::path& path, const std::vector<Eigen::Isometry3d>& poses) {
  std::ofstream f(path);
  f.precision(12);
  for (const auto& p : poses) {
    const Eigen::Matrix<double, 3, 4> m = p.matrix().topRows<3>();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) f << m(r, c) << (r == 2 && c == 3 ? "\n" : " ");
    }
  }
}

Eigen::Matrix3d AboutY(double deg) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

TEST(TrajectorySegments, RecoversAKnownLateralTurnAndStretchOfTheSteps) {
  if (!HavePython("numpy")) GTEST_SKIP() << "/usr/bin/python3 with numpy is absent";
  // Ground truth: an arc, 1 deg of yaw and 1 m forward a step. The estimate: the same
  // rotations; each step's translation turned by +0.5 deg about the camera's y axis (to the
  // right: lateral +0.5), and 10 % longer from step 21 on (21 steps of 40 keep their length,
  // so the median ratio is 1).
  constexpr int kSteps = 40;
  std::vector<Eigen::Isometry3d> gt{Eigen::Isometry3d::Identity()}, est = gt;
  for (int i = 0; i < kSteps; ++i) {
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = AboutY(1.0);
    step.translation() = AboutY(0.5) * Eigen::Vector3d(0, 0, 1);  // the chord of the arc
    gt.push_back(gt.back() * step);
    Eigen::Isometry3d e = step;
    e.translation() = (i >= 21 ? 1.1 : 1.0) * AboutY(0.5) * step.translation();
    est.push_back(est.back() * e);
  }
  const testing::TempDir tmp;
  const fs::path& dir = tmp.path();
  WritePoses(dir / "gt.txt", gt);
  WritePoses(dir / "est.txt", est);
  int status = 0;
  const auto lines = Lines(RunTool("trajectory_segments.py " + (dir / "gt.txt").string() + " " +
                                       (dir / "est.txt").string() + " 20",
                                   &status));
  ASSERT_EQ(status, 0);
  ASSERT_EQ(lines.size(), 4u);  // header, two segments, the whole
  // Columns: steps, rotation error, lateral, vertical, length, ground-truth yaw.
  for (size_t k : {1u, 2u}) {
    ASSERT_EQ(lines[k].size(), 6u);
    EXPECT_NEAR(std::stod(lines[k][1]), 0.0, 1e-3) << "the rotations are the ground truth's";
    EXPECT_NEAR(std::stod(lines[k][2]), 0.5, 0.01);
    EXPECT_NEAR(std::stod(lines[k][3]), 0.0, 0.01);
    EXPECT_NEAR(std::stod(lines[k][5]), 1.0, 0.01);
  }
  // Steps 0-19 keep their length; of 20-39, one does and 19 are 1.1 times longer.
  EXPECT_NEAR(std::stod(lines[1][4]), 1.0, 1e-3);
  EXPECT_NEAR(std::stod(lines[2][4]), (1.0 + 19 * 1.1) / 20, 1e-3);
}

TEST(StereoDepth, KnownDisparityGivesItsDepthAndRatiosPerRegion) {
  if (!HavePython("numpy, cv2")) GTEST_SKIP() << "/usr/bin/python3 with numpy and cv2 is absent";
  // A random texture and the same shifted left by 16 px: disparity 16 everywhere it overlaps,
  // depth fx B / 16 = 700 x 0.5 / 16 = 21.875 m.
  const testing::TempDir tmp;
  const fs::path seq = tmp / "stereo";
  fs::create_directories(seq / "image_0");
  fs::create_directories(seq / "image_1");
  std::mt19937 rng(7);
  cv::Mat small(24, 64, CV_8UC1);
  for (int r = 0; r < small.rows; ++r) {
    for (int c = 0; c < small.cols; ++c)
      small.at<uint8_t>(r, c) = static_cast<uint8_t>(rng() % 256);
  }
  cv::Mat left;
  cv::resize(small, left, cv::Size(640, 192), 0, 0, cv::INTER_LINEAR);
  cv::Mat right(left.size(), CV_8UC1, cv::Scalar(0));
  left.colRange(16, left.cols).copyTo(right.colRange(0, left.cols - 16));
  cv::imwrite((seq / "image_0" / "000000.png").string(), left);
  cv::imwrite((seq / "image_1" / "000000.png").string(), right);
  {
    std::ofstream calib(seq / "calib.txt");
    calib << "P0: 700 0 320 0 0 700 96 0 0 0 1 0\nP1: 700 0 320 -350 0 700 96 0 0 0 1 0\n";
    std::ofstream times(seq / "times.txt");
    times << "0.0\n";
  }
  const fs::path out = tmp / "stereo_out";
  int status = 0;
  RunTool("stereo_depth.py " + seq.string() + " " + out.string(), &status);
  ASSERT_EQ(status, 0);
  const cv::Mat d = cv::imread((out / "depth_2" / "000000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d.type(), CV_16UC1);
  std::vector<double> z;
  for (int r = 20; r < d.rows - 20; ++r) {
    for (int c = 160; c < d.cols - 40; ++c) {
      if (d.at<uint16_t>(r, c) > 0) z.push_back(d.at<uint16_t>(r, c) / 256.0);
    }
  }
  ASSERT_GT(z.size(), 10000u) << "matched almost nowhere";
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  EXPECT_NEAR(z[z.size() / 2], 21.875, 0.02 * 21.875);
  EXPECT_TRUE(fs::is_symlink(out / "image_0")) << "the images are linked, not copied";

  // --compare --truth: exact depth 10 m; the "network" 20 m in the upper 60 % of the rows and
  // 10 m below: ratios 0.5 and 1.0.
  const fs::path syn = tmp / "synthetic";
  fs::create_directories(syn / "image_2");
  fs::create_directories(syn / "depth_2");
  const fs::path net = tmp / "network";
  fs::create_directories(net);
  cv::Mat grey(100, 200, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::imwrite((syn / "image_2" / "000000.png").string(), grey);
  cv::imwrite((syn / "depth_2" / "000000.png").string(),
              cv::Mat(100, 200, CV_16UC1, cv::Scalar(10 * 256)));
  cv::Mat network(100, 200, CV_16UC1, cv::Scalar(10 * 256));
  network.rowRange(0, 60).setTo(20 * 256);
  cv::imwrite((net / "000000_depth.png").string(), network);
  const auto lines = Lines(RunTool(
      "stereo_depth.py " + syn.string() + " - --compare " + net.string() + " --truth", &status));
  ASSERT_EQ(status, 0);
  ASSERT_EQ(lines.size(), 3u);  // header, the frame, the median
  ASSERT_GE(lines[1].size(), 6u);
  EXPECT_NEAR(std::stod(lines[1][1]), 0.5, 1e-6);  // upper 60 %
  EXPECT_NEAR(std::stod(lines[1][2]), 1.0, 1e-6);  // lower 40 %
}

}  // namespace
}  // namespace devo
