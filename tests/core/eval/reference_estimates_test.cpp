// End-to-end checks on real estimates of real systems (ORB-SLAM, S-PTAM on KITTI 00; RGBD-SLAM
// on TUM fr1/xyz), against an independent NumPy implementation when python3-numpy is there.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/eval/evaluate.h"
#include "core/io/trajectory_io.h"
#include "tests/support/build_paths.h"
#include "tests/support/shared_data.h"

namespace devo {
namespace {

constexpr const char* kGt00 = "kitti_gt_poses/poses/00.txt";

std::optional<nlohmann::json> RunNumpy(const std::string& gt, const std::string& est,
                                       const std::string& align, const std::string& precision) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) return std::nullopt;
  const std::string cmd = std::string("/usr/bin/python3 ") + testing::SourceDir() +
                          "/tools/traj_eval_numpy.py '" + gt + "' '" + est + "' --align " + align +
                          " --precision " + precision;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  char buf[4096];
  while (pipe && std::fgets(buf, sizeof buf, pipe.get())) out += buf;
  return nlohmann::json::parse(out);
}

class ReferenceEstimates : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

TEST_P(ReferenceEstimates, MatchTheIndependentNumpyImplementation) {
  const auto [name, align] = GetParam();
  const std::string est_rel = std::string("reference_estimates/evo_KITTI_00/") + name;
  DEVO_REQUIRE_SHARED(kGt00);
  DEVO_REQUIRE_SHARED(est_rel);
  const Trajectory gt = ReadTrajectory(testing::SharedData(kGt00));
  const Trajectory est = ReadTrajectory(testing::SharedData(est_rel));
  EvalOptions o;
  o.align = ParseAlignMode(align);
  const SequenceEvaluation r = EvaluateSequence(gt, est, o, "00");
  EXPECT_EQ(r.frames, 4541u);
  EXPECT_NEAR(r.gt_path_length_m, 3724.2, 0.1);  // KITTI 00 is 3.7 km
  EXPECT_GT(r.kitti.segments, 3000);
  EXPECT_LT(r.kitti.t_err_percent, 5.0);
  EXPECT_GT(r.kitti.t_err_percent, 0.1);

  // Float (devkit) and double agree within 1e-4 relative on real data.
  EvalOptions d = o;
  d.kitti.precision = Precision::kDouble;
  const SequenceEvaluation rd = EvaluateSequence(gt, est, d, "00");
  EXPECT_NEAR(r.kitti.t_err_percent / rd.kitti.t_err_percent, 1.0, 1e-4);
  EXPECT_NEAR(r.kitti.r_err_deg_per_100m / rd.kitti.r_err_deg_per_100m, 1.0, 1e-4);

  const auto np = RunNumpy(testing::SharedData(kGt00).string(),
                           testing::SharedData(est_rel).string(), align, "float");
  if (!np)
    GTEST_SKIP() << "/usr/bin/python3 with numpy is absent: the cross-check with NumPy did not run";
  const auto& j = *np;
  EXPECT_EQ(j["kitti"]["segments"].get<int>(), r.kitti.segments);
  EXPECT_NEAR(j["kitti"]["t_err_percent"].get<double>() / r.kitti.t_err_percent, 1.0, 2e-6);
  EXPECT_NEAR(j["kitti"]["r_err_deg_per_100m"].get<double>() / r.kitti.r_err_deg_per_100m, 1.0,
              2e-5);
  EXPECT_NEAR(j["alignment"]["scale"].get<double>(), r.alignment.scale, 1e-9);
  EXPECT_NEAR(j["ate"]["rmse_m"].get<double>(), r.ate.rmse, 1e-9);
  EXPECT_NEAR(j["ate"]["median_m"].get<double>(), r.ate.median, 1e-9);
  EXPECT_NEAR(j["ate"]["max_m"].get<double>(), r.ate.max, 1e-9);
  // NumPy inverts the (rounded, not quite orthonormal) poses in general, devo rigidly: 1e-6.
  EXPECT_NEAR(j["rpe"]["trans_rmse_m"].get<double>() / r.rpe_translation.rmse, 1.0, 1e-6);
  EXPECT_NEAR(j["rpe"]["rot_rmse_deg"].get<double>() / r.rpe_rotation.rmse, 1.0, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Kitti00, ReferenceEstimates,
                         ::testing::Values(std::make_tuple("KITTI_00_ORB.txt", "sim3"),
                                           std::make_tuple("KITTI_00_ORB.txt", "none"),
                                           std::make_tuple("KITTI_00_SPTAM.txt", "se3"),
                                           std::make_tuple("KITTI_00_SPTAM.txt", "scale")),
                         [](const auto& info) {
                           std::string name = std::get<0>(info.param);
                           name = name.substr(9, name.size() - 13) + "_" + std::get<1>(info.param);
                           return name;
                         });

TEST(ReferenceEstimatesTum, RgbdSlamOnFr1XyzIsMatchedByTime) {
  const char* gt_rel = "reference_estimates/evo_TUM_fr1_xyz/freiburg1_xyz-groundtruth.txt";
  const char* est_rel = "reference_estimates/evo_TUM_fr1_xyz/freiburg1_xyz-rgbdslam.txt";
  DEVO_REQUIRE_SHARED(gt_rel);
  DEVO_REQUIRE_SHARED(est_rel);
  const Trajectory gt = ReadTrajectory(testing::SharedData(gt_rel));
  const Trajectory est = ReadTrajectory(testing::SharedData(est_rel));
  EvalOptions o;
  o.align = AlignMode::kSe3;
  const SequenceEvaluation r = EvaluateSequence(gt, est, o, "fr1_xyz");
  EXPECT_EQ(r.match, MatchMethod::kTimestamp);
  EXPECT_GT(r.frames, 700u);  // 789 estimates, ground truth at 100 Hz
  EXPECT_LE(r.frames, est.size());
  // RGBD-SLAM is a good RGB-D system on this easy sequence: centimetre ATE.
  EXPECT_LT(r.ate.rmse, 0.05);
  EXPECT_GT(r.ate.rmse, 0.001);
}

}  // namespace
}  // namespace devo
