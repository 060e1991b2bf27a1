#include "core/io/trajectory_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <utility>

#include <Eigen/Geometry>

#include "tests/support/error_matchers.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

Trajectory RandomTrajectory(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    t.world_from_cam.push_back(MakePose(r, Eigen::Vector3d(100 * u(rng), u(rng), 500 * u(rng))));
    t.timestamps_s.push_back(1305031102.0 + 0.1 * i);
    t.frame_indices.push_back(3 * i + 1);
  }
  return t;
}

const std::string kLine12 = "1 0 0 0 0 1 0 0 0 0 1 0\n";

TEST(TrajectoryIo, KittiRoundTripKeepsTenSignificantDigits) {
  testing::TempDir dir;
  const Trajectory t = RandomTrajectory(20, 1);
  WriteTrajectory(dir / "t.txt", t, TrajectoryFormat::kKitti);
  const TrajectoryFile back = ReadTrajectoryFile(dir / "t.txt");
  EXPECT_EQ(back.format, TrajectoryFormat::kKitti);
  ASSERT_EQ(back.trajectory.size(), 20u);
  EXPECT_FALSE(back.trajectory.has_frame_indices());
  EXPECT_EQ(back.off_orthonormal, 0);
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_LT((back.trajectory.world_from_cam[i] - t.world_from_cam[i]).cwiseAbs().maxCoeff(),
              5e-7);
    EXPECT_LT(OrthonormalityError(back.trajectory.world_from_cam[i].topLeftCorner<3, 3>()), 1e-9);
  }
}

TEST(TrajectoryIo, IndexedRoundTripKeepsIndices) {
  testing::TempDir dir;
  const Trajectory t = RandomTrajectory(5, 2);
  WriteTrajectory(dir / "t.txt", t, TrajectoryFormat::kKittiIndexed);
  const TrajectoryFile back = ReadTrajectoryFile(dir / "t.txt");
  EXPECT_EQ(back.format, TrajectoryFormat::kKittiIndexed);
  EXPECT_EQ(back.trajectory.frame_indices, t.frame_indices);
}

TEST(TrajectoryIo, TumRoundTripKeepsPoseAndTime) {
  testing::TempDir dir;
  const Trajectory t = RandomTrajectory(10, 3);
  WriteTrajectory(dir / "t.tum", t, TrajectoryFormat::kTum);
  const TrajectoryFile back = ReadTrajectoryFile(dir / "t.tum");
  EXPECT_EQ(back.format, TrajectoryFormat::kTum);
  ASSERT_EQ(back.trajectory.size(), 10u);
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(back.trajectory.timestamps_s[i], t.timestamps_s[i], 1e-6);
    EXPECT_TRUE(back.trajectory.world_from_cam[i].isApprox(t.world_from_cam[i], 1e-8));
  }
}

TEST(TrajectoryIo, TumTimestampsReadBackExactlyHoweverClose) {
  // A file the fuzzer found: timestamps 6e-17 s apart read, but nine decimals wrote both as
  // 0.000000000 and the copy did not read back. Now every timestamp the reader takes is
  // written as the same number: nine decimals where they do, the shortest exact text else.
  for (const auto& [start, step] : {std::pair{0.0, 6e-17}, std::pair{0.1, 1e-9},
                                    std::pair{4.5e6, 1e-9}, std::pair{1.3e9, 1e-6}}) {
    std::string text;
    for (int i = 0; i < 5; ++i) {
      char line[64];
      std::snprintf(line, sizeof line, "%.17g 0 0 0 0 0 0 1\n", start + i * step);
      text += line;
    }
    const TrajectoryFile first = ParseTrajectoryText(text, "close.txt");
    const std::string written = FormatTrajectory(first.trajectory, TrajectoryFormat::kTum);
    const TrajectoryFile back = ParseTrajectoryText(written, "back.txt", {TrajectoryFormat::kTum});
    EXPECT_EQ(back.trajectory.timestamps_s, first.trajectory.timestamps_s) << start;
  }
  // What nine decimals hold is still written with nine.
  Trajectory t;
  t.world_from_cam = {Pose::Identity()};
  t.timestamps_s = {0.1036};
  EXPECT_EQ(FormatTrajectory(t, TrajectoryFormat::kTum).substr(0, 12), "0.103600000 ");
}

TEST(TrajectoryIo, TumReaderSkipsCommentsAndNormalisesQuaternions) {
  testing::TempDir dir;
  const auto p = dir.Write(
      "gt.txt", "# timestamp tx ty tz qx qy qz qw\n1.0 1 2 3 0 0 0 2\n2.0 1 2 3 0 0 1 1\n");
  const Trajectory t = ReadTrajectory(p);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_TRUE((t.world_from_cam[0].topLeftCorner<3, 3>().isIdentity(1e-15)));
  EXPECT_NEAR(RotationAngleRad(t.world_from_cam[1].topLeftCorner<3, 3>()), M_PI / 2, 1e-12);
  EXPECT_EQ(t.world_from_cam[1](0, 3), 1.0);
}

TEST(TrajectoryIo, WritesNineDecimalsInExponentForm) {
  Trajectory t;
  t.world_from_cam.push_back(Pose::Identity());
  const std::string text = FormatTrajectory(t, TrajectoryFormat::kKitti);
  EXPECT_EQ(text.substr(0, 16), "1.000000000e+00 ");
}

TEST(TrajectoryIo, WarnsButReadsOffOrthonormalRotations) {
  testing::TempDir dir;
  const auto p = dir.Write("t.txt", kLine12 + "1.001 0 0 0 0 1 0 0 0 0 1 0\n");
  const TrajectoryFile f = ReadTrajectoryFile(p);
  EXPECT_EQ(f.off_orthonormal, 1);
  EXPECT_EQ(f.trajectory.size(), 2u);
}

TEST(TrajectoryIo, BadInputNamesFileAndLine) {
  testing::TempDir dir;
  EXPECT_INPUT_ERROR(ReadTrajectory(dir / "missing.txt"), IoError, 0, "file not found");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("empty.txt", "")), IoError, 0, "no poses");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("blank.txt", "\n  \n")), IoError, 0, "no poses");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("short.txt", kLine12 + "1 0 0 0 0 1 0 0 0 0 1\n")),
                     IoError, 2, "expected 12 numbers (kitti format), found 11");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("odd.txt", "1 2 3\n")), IoError, 1,
                     "expected 12 (KITTI), 13 (indexed KITTI) or 8 (TUM) numbers, found 3");
  EXPECT_INPUT_ERROR(
      ReadTrajectory(dir.Write("word.txt", kLine12 + kLine12 + "1 0 0 0 0 1 0 zero 0 0 1 0\n")),
      IoError, 3, "'zero' is not a number");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("nan.txt", "1 0 0 nan 0 1 0 0 0 0 1 0\n")), IoError,
                     1, "not finite");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("inf.txt", kLine12 + "1 0 0 0 0 1 0 0 0 0 1 inf\n")),
                     IoError, 2, "not finite");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("gap.txt", kLine12 + "\n" + kLine12)), IoError, 2,
                     "blank line inside the trajectory");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("idx.txt", "5 " + kLine12 + "5 " + kLine12)), IoError,
                     2, "strictly increasing");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("neg.txt", "-1 " + kLine12)), IoError, 1,
                     "non-negative integer");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("frac.txt", "1.5 " + kLine12)), IoError, 1,
                     "non-negative integer");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("q.txt", "1 0 0 0 0 0 0 0\n")), IoError, 1,
                     "zero length");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("t.txt", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n")),
                     IoError, 2, "timestamps must be strictly increasing");
  EXPECT_INPUT_ERROR(ReadTrajectory(dir.Write("forced.txt", kLine12), TrajectoryFormat::kTum),
                     IoError, 1, "expected 8 numbers (tum format), found 12");
}

TEST(TrajectoryIo, FormatNamesRoundTrip) {
  for (auto f : {TrajectoryFormat::kAuto, TrajectoryFormat::kKitti, TrajectoryFormat::kKittiIndexed,
                 TrajectoryFormat::kTum}) {
    EXPECT_EQ(ParseTrajectoryFormat(ToString(f)), f);
  }
  EXPECT_THROW(ParseTrajectoryFormat("euroc"), ConfigError);
}

}  // namespace
}  // namespace devo
