// The devo binary as a user meets it: exit codes, one-line errors naming file and line, JSON.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "tests/support/build_paths.h"
#include "tests/support/devo_cli.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

using Result = testing::DevoResult;
Result Devo(const std::string& args) { return testing::RunDevo(args); }

std::string Line12(double z) {
  std::ostringstream s;
  s << "1 0 0 0 0 1 0 0 0 0 1 " << z << "\n";
  return s.str();
}

std::string Straight(int n, double step) {
  std::string out;
  for (int i = 0; i < n; ++i) out += Line12(step * i);
  return out;
}

TEST(Cli, VersionAndHelp) {
  EXPECT_EQ(Devo("--version").code, 0);
  EXPECT_NE(Devo("--version").output.find("devo "), std::string::npos);
  const Result help = Devo("eval --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.output.find("--align"), std::string::npos);
  EXPECT_EQ(Devo("").code, 2);  // a subcommand is required
}

class CliBadInput : public ::testing::Test {
 protected:
  Result Eval(const std::string& gt_text, const std::string& est_text,
              const std::string& extra = "") {
    const auto gt = dir_.Write("gt.txt", gt_text);
    const auto est = dir_.Write("est.txt", est_text);
    return Devo("eval --gt " + gt.string() + " --est " + est.string() + " " + extra);
  }
  void ExpectError(const Result& r, const std::string& substring) {
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(substring), std::string::npos) << r.output;
    // One line: the error itself.
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
  testing::TempDir dir_;
};

TEST_F(CliBadInput, EachBadInputIsOneLineAndExitCode2) {
  const std::string good = Straight(20, 1.0);
  ExpectError(Eval(good, Straight(19, 1.0) + "1 0 0 0 0 1 0 0 0 0 1\n"),
              "est.txt:20: expected 12 numbers (kitti format), found 11");
  ExpectError(Eval(good, Line12(0) + "1 0 0 0 0 1 0 0 0 0 1 zz\n"),
              "est.txt:2: 'zz' is not a number");
  ExpectError(Eval(good, Line12(0) + "1 0 0 0 0 1 0 0 0 0 1 nan\n"),
              "est.txt:2: value 'nan' is not finite");
  ExpectError(Eval(good, Line12(0) + "1 0 0 0 0 1 0 0 0 0 1 -inf\n"),
              "est.txt:2: value '-inf' is not finite");
  ExpectError(Eval("", good), "gt.txt: no poses in file");
  ExpectError(Eval(good, Straight(19, 1.0)), "est.txt: 19 poses, but the ground truth");
  ExpectError(Eval(good, good, "--align se3"), "degenerate alignment");
  ExpectError(
      Devo("eval --gt " + (dir_ / "nope.txt").string() + " --est " + (dir_ / "nope.txt").string()),
      "nope.txt: file not found");
  ExpectError(Eval(good, good, "--align affine"), "--align");
  ExpectError(Eval(good, good, "--segment-lengths 10,-5"), "--segment-lengths");
}

TEST_F(CliBadInput, OffOrthonormalRotationIsOnlyAWarning) {
  const std::string good = Straight(20, 1.0);
  const Result r = Eval(good, "1.01 0 0 0 0 1 0 0 0 0 1 0\n" + good.substr(good.find('\n') + 1));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("not orthonormal"), std::string::npos) << r.output;
}

TEST_F(CliBadInput, JsonHasTheStableKeysAndNullsWithoutSegments) {
  const auto gt = dir_.Write("gt.txt", Straight(60, 1.0));
  const auto est = dir_.Write("est.txt", Straight(60, 1.02));
  const Result r = Devo("eval -q --gt " + gt.string() + " --est " + est.string() +
                        " --align scale --json " + (dir_ / "e.json").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir_ / "e.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames"], 60);
  EXPECT_EQ(j["alignment"]["mode"], "scale");
  EXPECT_NEAR(j["alignment"]["scale"].get<double>(), 1.0 / 1.02, 1e-9);
  EXPECT_TRUE(j["kitti"]["t_err_percent"].is_null());
  EXPECT_TRUE(j["kitti"]["r_err_deg_per_100m"].is_null());
  EXPECT_EQ(j["kitti"]["segments"], 0);
  for (const char* k : {"rmse_m", "mean_m", "median_m", "max_m"})
    EXPECT_TRUE(j["ate"].contains(k)) << k;
  for (const char* k : {"delta_frames", "trans_rmse_m", "rot_rmse_deg"})
    EXPECT_TRUE(j["rpe"].contains(k)) << k;
  EXPECT_LT(j["ate"]["rmse_m"].get<double>(), 1e-9);

  // Short segments on request, labelled as non-standard.
  const Result s = Devo("eval --gt " + gt.string() + " --est " + est.string() +
                        " --segment-lengths 10,20 --json " + (dir_ / "s.json").string());
  ASSERT_EQ(s.code, 0) << s.output;
  EXPECT_NE(s.output.find("NON-STANDARD"), std::string::npos);
  std::ifstream sin(dir_ / "s.json");
  const auto sj = nlohmann::json::parse(sin);
  EXPECT_FALSE(sj["kitti"]["standard"].get<bool>());
  // 5 segments of 10 m at 2 % x 11/10 and 4 of 20 m at 2 % x 21/20 (hand-worked as in the unit
  // test).
  EXPECT_NEAR(sj["kitti"]["t_err_percent"].get<double>(), (5 * 2.2 + 4 * 2.1) / 9.0, 1e-3);
}

TEST(Cli, SeveralSequencesGiveOnePooledFigure) {
  DEVO_REQUIRE_SHARED("kitti_gt_poses/poses/04.txt");
  testing::TempDir dir;
  // Estimates: the ground truths of 03 and 04 with a 1 % scale error.
  for (const char* seq : {"03", "04"}) {
    std::ifstream in(testing::SharedData(std::string("kitti_gt_poses/poses/") + seq + ".txt"));
    std::ofstream out(dir / (std::string(seq) + ".txt"));
    double v[12];
    while (in >> v[0]) {
      for (int i = 1; i < 12; ++i) in >> v[i];
      v[3] *= 1.01, v[7] *= 1.01, v[11] *= 1.01;
      for (int i = 0; i < 12; ++i) out << v[i] << (i == 11 ? '\n' : ' ');
    }
  }
  const Result r = Devo("eval --gt-dir " + testing::SharedData("kitti_gt_poses").string() +
                        " --est-dir " + dir.path().string() + " --seqs 03,04 --json " +
                        (dir / "multi.json").string() + " --plot " + (dir / "plots").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "multi.json");
  const auto j = nlohmann::json::parse(in);
  const int n03 = j["sequences"]["03"]["kitti"]["segments"];
  const int n04 = j["sequences"]["04"]["kitti"]["segments"];
  EXPECT_EQ(j["pooled"]["segments"].get<int>(), n03 + n04);
  // A 1 % scale error is a ~1 % translation error on every segment.
  EXPECT_NEAR(j["pooled"]["t_err_percent"].get<double>(), 1.0, 0.05);
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/03_path.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/pooled_tl.png"));
}

TEST(Cli, DemoRunsTheWholePipeline) {
  testing::TempDir dir;
  const Result r = Devo("demo --frames 12 --sequences " + (dir / "seqs").string() + " --out " +
                        (dir / "demo").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("ATE (sim3)"), std::string::npos) << r.output;
  for (const char* f :
       {"trajectory.txt", "trajectory_tum.txt", "raw_trajectory.txt", "eval.json", "config.yaml",
        "map.bt", "map.ot", "cloud.pcd", "cloud.ply", "keyframes/keyframes.txt"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / f)) << f;
  }
  std::ifstream in(dir / "demo" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("frames").get<int>(), 12);
  // Every stage ran: the network's two on every frame, the tracker on every frame after the
  // first, the window and the map at least once, each taking time.
  const auto& calls = j.at("stage_calls");
  EXPECT_EQ(calls.at("depth").get<int>(), 12);
  EXPECT_EQ(calls.at("pose").get<int>(), 11);
  EXPECT_EQ(calls.at("track").get<int>(), 11);
  for (const char* stage : {"depth", "pose", "track", "refine", "map"}) {
    EXPECT_GT(calls.at(stage).get<int>(), 0) << stage;
    EXPECT_GT(j.at("stage_ms").at(stage).get<double>(), 0.0) << stage;
  }
  // The CPU time of the window solves and the tracking: some, and no more than their wall time
  // (one thread each; 1 ms for the clocks' granularity).
  for (const char* stage : {"track", "refine"}) {
    const double cpu = j.at("stage_cpu_ms").at(stage).get<double>();
    EXPECT_GT(cpu, 0.0) << stage;
    EXPECT_LE(cpu, j.at("stage_ms").at(stage).get<double>() + 1.0) << stage;
  }
  EXPECT_GT(j.at("refine").at("windows").get<int>(), 0);
  EXPECT_EQ(j.at("refine").at("usable").get<int>(), j.at("refine").at("windows").get<int>());
  EXPECT_EQ(j.at("tracking").at("failed").get<int>(), 0);
  EXPECT_NEAR(j.at("fps").get<double>() * j.at("seconds").get<double>(), 12.0, 1e-6);
  EXPECT_FALSE(j.at("partial").get<bool>());
  // The printed figure is the evaluation's, and the backend improves on the pose network's
  // chain (seed 101, held out of the demo model's training; measured on these 12 frames:
  // refined 0.002 m, raw 0.031 m with the stage-4 model; 0.005 / 0.057 m with stage 2).
  const auto e = nlohmann::json::parse(std::ifstream(dir / "demo" / "eval.json"));
  const double refined = j.at("eval").at("ate_rmse_m").at("refined").get<double>();
  const double raw = j.at("eval").at("ate_rmse_m").at("raw").get<double>();
  EXPECT_NEAR(e.at("ate").at("rmse_m").get<double>(), refined, 1e-9);
  char printed[64];
  std::snprintf(printed, sizeof printed, "refined %.3f m", refined);
  EXPECT_NE(r.output.find(printed), std::string::npos) << r.output;
  EXPECT_LT(refined, 0.02);
  EXPECT_LT(refined, 0.5 * raw);
  // The trajectory has a pose for every frame, not only keyframes.
  std::ifstream t(dir / "demo" / "trajectory.txt");
  int lines = 0;
  for (std::string l; std::getline(t, l);) ++lines;
  EXPECT_EQ(lines, 12);
  // The map holds points where the generator put surfaces (the demo map's accuracy is checked
  // by Cli.MapAccuracyAgainstTheGeneratorsSurfaces).
  EXPECT_GT(j.at("map").at("cloud_points").get<int64_t>(), 1000) << j.at("map").dump();
}

TEST(Cli, MapAccuracyAgainstTheGeneratorsSurfaces) {
  // A run folder made by hand from the ground truth seen through a known similarity
  // (p_truth = s R p_run + t, s = 0.5, R a 30 deg turn about the vertical): the keyframes'
  // poses and depths are in the run's frame and units, so `devo map --truth` must undo the
  // similarity to find the generator's surfaces.
  testing::TempDir dir;
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() +
                 " --frames 13 --seed 5 --width 320 --height 96 --supersample 1 --moving 0")
                .code,
            0);
  const std::filesystem::path seq = dir / "data" / "sequences" / "00";
  const double s = 0.5, angle = 30 * M_PI / 180, c = std::cos(angle), sn = std::sin(angle);
  const double r[3][3] = {{c, 0, sn}, {0, 1, 0}, {-sn, 0, c}};
  const double t[3] = {3.0, -1.0, 7.0};
  std::ifstream calib(seq / "calib.txt");
  std::string line, p2;
  while (std::getline(calib, line))
    if (line.rfind("P2:", 0) == 0) p2 = line;
  std::istringstream pin(p2.substr(3));
  double p[12];
  for (double& v : p) pin >> v;
  std::filesystem::create_directories(dir / "run" / "keyframes");
  std::ofstream list(dir / "run" / "keyframes" / "keyframes.txt");
  list << "# frame fx fy cx cy width height: " << p[0] << " " << p[5] << " " << p[2] << " " << p[6]
       << " 320 96\n";
  std::ifstream poses(dir / "data" / "poses" / "00.txt");
  for (int frame = 0; std::getline(poses, line); ++frame) {
    if (frame % 2 != 0) continue;
    std::istringstream in(line);
    double g[12];
    for (double& v : g) in >> v;
    // Run pose: R_run = R^T R_truth, t_run = R^T (t_truth - t) / s.
    list << frame;
    double rr[3][3], tt[3];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        rr[i][j] = 0;
        for (int k = 0; k < 3; ++k) rr[i][j] += r[k][i] * g[k * 4 + j];
      }
      tt[i] = 0;
      for (int k = 0; k < 3; ++k) tt[i] += r[k][i] * (g[k * 4 + 3] - t[k]) / s;
    }
    for (int i = 0; i < 3; ++i)
      list << " " << rr[i][0] << " " << rr[i][1] << " " << rr[i][2] << " " << tt[i];
    list << "\n";
    char name[16];
    std::snprintf(name, sizeof name, "%06d", frame);
    std::filesystem::copy_file(seq / "image_2" / (std::string(name) + ".png"),
                               dir / "run" / "keyframes" / (std::string(name) + ".png"));
    cv::Mat depth =
        cv::imread((seq / "depth_2" / (std::string(name) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1);
    depth.convertTo(depth, CV_16UC1, 1.0 / s);  // the run's units: depth / s
    cv::imwrite((dir / "run" / "keyframes" / (std::string(name) + "_depth.png")).string(), depth);
  }
  list.close();
  {
    std::ofstream config(dir / "run" / "config.yaml");
    config
        << "map:\n  resolution_m: 0.25\n  max_range_m: 20\n  min_depth_m: 0.5\n  pixel_step: 1\n";
  }
  const Result map =
      Devo("map --in " + (dir / "run").string() + " --out " + (dir / "m.ot").string() +
           " --truth " + seq.string() + " --json " + (dir / "acc.json").string());
  ASSERT_EQ(map.code, 0) << map.output;
  std::ifstream in(dir / "acc.json");
  const auto j = nlohmann::json::parse(in);
  std::printf("map of the similar run: precision %.3f, recall %.3f, sim3 scale %.4f\n",
              j.at("precision").get<double>(), j.at("recall").get<double>(),
              j.at("sim3_scale").get<double>());
  EXPECT_NEAR(j.at("sim3_scale").get<double>(), s, 1e-3);
  EXPECT_GE(j.at("precision").get<double>(), 0.9);
  EXPECT_GE(j.at("recall").get<double>(), 0.85);
  EXPECT_EQ(j.at("keyframes").get<int>(), 7);
  // A sequence folder without a valid synth.json is one clear error.
  {
    std::ofstream bad(dir / "run" / "synth.json");
    bad << "{\"generator\": \"devo synth\", \"seed\": 5}";
  }
  const Result bad = Devo("map --in " + (dir / "run").string() + " --out " +
                          (dir / "m2.ot").string() + " --truth " + (dir / "run").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("synth.json"), std::string::npos) << bad.output;
}

// Rows of a KITTI trajectory file.
std::vector<std::vector<double>> ReadRows(const std::filesystem::path& path) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::vector<double> v(12);
    for (double& x : v) ls >> x;
    rows.push_back(v);
  }
  return rows;
}

TEST(Cli, NetworkScaleMultipliesTheTranslations) {
  // The raw pose-network chain with network_scale 2.5 is the chain with 1, translations times
  // 2.5 and rotations equal (refinement off, so nothing else depends on the scale).
  testing::TempDir dir;
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() +
                 " --frames 6 --seed 7 --width 320 --height 96 --supersample 1")
                .code,
            0);
  const std::string seq = (dir / "data" / "sequences" / "00").string();
  std::vector<std::vector<double>> poses[2];
  const double scales[2] = {1.0, 2.5};
  for (int i = 0; i < 2; ++i) {
    const std::filesystem::path config = dir / ("c" + std::to_string(i) + ".yaml");
    std::ofstream(config) << "work_width: 320\nnetwork_scale: " << scales[i]
                          << "\nrefine:\n  enabled: false\nmap:\n  enabled: false\n";
    const std::filesystem::path out = dir / ("run" + std::to_string(i));
    const Result r = Devo("run --sequence " + seq + " --model " + testing::SourceDir() +
                          "/models/devnet_r18_k24_96x320 --config " + config.string() + " --out " +
                          out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    poses[i] = ReadRows(out / "raw_trajectory.txt");
  }
  ASSERT_EQ(poses[0].size(), 6u);
  ASSERT_EQ(poses[1].size(), 6u);
  double moved = 0;
  for (size_t f = 0; f < 6; ++f) {
    for (int k = 0; k < 12; ++k) {
      const bool translation = k % 4 == 3;
      const double expect = poses[0][f][k] * (translation ? 2.5 : 1.0);
      EXPECT_NEAR(poses[1][f][k], expect, 1e-6 + 1e-6 * std::abs(expect)) << f << " " << k;
      if (translation) moved += std::abs(poses[0][f][k]);
    }
  }
  EXPECT_GT(moved, 0.0);
}

double PathLength(const std::vector<std::vector<double>>& rows) {
  double len = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const double dx = rows[i][3] - rows[i - 1][3], dy = rows[i][7] - rows[i - 1][7],
                 dz = rows[i][11] - rows[i - 1][11];
    len += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return len;
}

TEST(Cli, CameraHeightGivesTheTrajectoryItsMetricScale) {
  // Exact depth (oracle), so the refined road points are exact: the camera's true height gives
  // the true path length; claiming twice the height doubles every translation.
  testing::TempDir dir;
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() +
                 " --frames 16 --seed 9 --width 320 --height 96 --supersample 1")
                .code,
            0);
  const std::string seq = (dir / "data" / "sequences" / "00").string();
  const std::filesystem::path config = dir / "c.yaml";
  std::ofstream(config) << "work_width: 320\noracle_depth: true\nmap:\n  enabled: false\n";
  std::vector<std::vector<double>> rows[2];
  const char* heights[2] = {"auto", "3.3"};
  for (int i = 0; i < 2; ++i) {
    const std::filesystem::path out = dir / ("run" + std::to_string(i));
    const Result r = Devo("run --sequence " + seq + " --config " + config.string() +
                          " --camera-height " + heights[i] + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    rows[i] = ReadRows(out / "trajectory.txt");
    ASSERT_EQ(rows[i].size(), 16u);
    const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    const auto& ch = summary.at("camera_height");
    EXPECT_DOUBLE_EQ(ch.at("height_m").get<double>(), i == 0 ? 1.65 : 3.3);
    EXPECT_GE(ch.at("keyframes_with_plane").get<int>(), 4)
        << ch.dump();  // ~10 points each at 320x96
  }
  const auto truth = ReadRows(dir / "data" / "poses" / "00.txt");
  EXPECT_NEAR(PathLength(rows[0]) / PathLength(truth), 1.0, 0.03);
  EXPECT_NEAR(PathLength(rows[1]) / PathLength(rows[0]), 2.0, 1e-6);
  // The road's pixels aligned with the next keyframe instead (camera_height.road_alignment):
  // every keyframe but the last takes that plane, and the path is as long to 5 % (at 320x96 the
  // synthetic road's faint texture gives a few per cent a keyframe; RoadAlignment's tests).
  const std::filesystem::path aligned = dir / "c_aligned.yaml";
  std::ofstream(aligned) << "work_width: 320\noracle_depth: true\nmap:\n  enabled: false\n"
                         << "camera_height:\n  road_alignment: true\n";
  const Result ra = Devo("run --sequence " + seq + " --config " + aligned.string() +
                         " --camera-height auto --out " + (dir / "aligned").string());
  ASSERT_EQ(ra.code, 0) << ra.output;
  const auto ch =
      nlohmann::json::parse(std::ifstream(dir / "aligned" / "summary.json")).at("camera_height");
  EXPECT_GE(ch.at("keyframes_aligned").get<int>(), ch.at("keyframes").get<int>() - 2) << ch.dump();
  EXPECT_NEAR(PathLength(ReadRows(dir / "aligned" / "trajectory.txt")) / PathLength(truth), 1.0,
              0.05);
  // A height that is not a number is refused before anything is written.
  const Result bad = Devo("run --sequence " + seq + " --config " + config.string() +
                          " --camera-height tall --out " + (dir / "bad").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--camera-height"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

TEST(Cli, CalibrateWritesTheScaleThatMakesDepthMetric) {
  testing::TempDir dir;
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() +
                 " --frames 9 --seed 33 --width 320 --height 96 --supersample 1")
                .code,
            0);
  const std::filesystem::path model = dir / "model";
  std::filesystem::copy(
      std::filesystem::path(testing::SourceDir()) / "models" / "devnet_r18_k24_96x320", model);
  // Forget the bundled scale: the folder is in network units, as an uncalibrated model.
  auto meta = nlohmann::json::parse(std::ifstream(model / "meta.json"));
  meta.erase("metres_per_unit");
  meta.erase("scale_source");
  std::ofstream(model / "meta.json") << meta.dump(2);
  const std::string data = (dir / "data").string();
  const std::filesystem::path before = dir / "before.json", after = dir / "after.json";
  const Result units = Devo("eval-depth --model " + model.string() + " --data " + data +
                            " --every 4 --no-median-scaling --json " + before.string());
  ASSERT_EQ(units.code, 0) << units.output;
  EXPECT_NE(units.output.find("no metres_per_unit"), std::string::npos) << units.output;
  const Result cal = Devo("calibrate --model " + model.string() + " --data " + data + " --every 4");
  ASSERT_EQ(cal.code, 0) << cal.output;
  const auto written = nlohmann::json::parse(std::ifstream(model / "meta.json"));
  const double scale = written.at("metres_per_unit").get<double>();
  EXPECT_GT(scale, 5.0);  // the demo model's units are ~1/23 m
  EXPECT_NE(written.at("scale_source").get<std::string>().find("devo calibrate"),
            std::string::npos);
  const auto b = nlohmann::json::parse(std::ifstream(before));
  EXPECT_NEAR(b.at("median_scale_mean").get<double>() / scale, 1.0, 0.1);  // the same ratio
  ASSERT_EQ(Devo("eval-depth --model " + model.string() + " --data " + data +
                 " --every 4 --no-median-scaling --json " + after.string())
                .code,
            0);
  const auto a = nlohmann::json::parse(std::ifstream(after));
  EXPECT_NEAR(a.at("median_scale_mean").get<double>(), 1.0, 0.1);  // now metric
  EXPECT_LT(a.at("abs_rel").get<double>(), b.at("abs_rel").get<double>());
}

TEST(Cli, KittiRootRunsEachSequenceAndWritesThePooledReport) {
  testing::TempDir dir;
  for (const char* id : {"00", "01"}) {
    ASSERT_EQ(Devo("synth --out " + (dir / "root").string() + " --sequence " + id +
                   " --frames 5 --seed 1" + id + " --width 320 --height 96 --supersample 1")
                  .code,
              0);
  }
  const std::filesystem::path config = dir / "c.yaml";
  std::ofstream(config) << "work_width: 320\nrefine:\n  enabled: false\nmap:\n  enabled: false\n";
  const std::filesystem::path out = dir / "out";
  const Result r = Devo("run --kitti-root " + (dir / "root").string() + " --seqs 00,01 --config " +
                        config.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* id : {"00", "01"}) {
    EXPECT_EQ(ReadRows(out / id / "trajectory.txt").size(), 5u) << id;
    EXPECT_EQ(ReadRows(out / "trajectories" / (std::string(id) + ".txt")).size(), 5u) << id;
    EXPECT_TRUE(std::filesystem::exists(out / id / "eval.json")) << id;
  }
  const auto pooled = nlohmann::json::parse(std::ifstream(out / "eval.json"));
  EXPECT_NE(pooled.dump().find("\"01\""), std::string::npos) << pooled.dump().substr(0, 300);
  EXPECT_NE(r.output.find("pooled"), std::string::npos) << r.output;
  // --sequence and --kitti-root exclude each other; --seqs needs --kitti-root.
  EXPECT_EQ(Devo("run --kitti-root " + (dir / "root").string() + " --sequence x --seqs 00 --out " +
                 (dir / "x").string())
                .code,
            2);
  EXPECT_EQ(Devo("run --seqs 00 --out " + (dir / "y").string()).code, 2);
}

}  // namespace
}  // namespace devo
