// Faults on a sequence with exact ground truth (`devo synth --faults`): black frames, a camera
// standing still, an exposure jump of x2, motion blur and truncated image files. With
// `--on-bad-frame skip` the run completes with one pose per frame, says what it did with each
// fault in summary.json, and stays about as accurate as on the same sequence without faults.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/devo_cli.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {
namespace fs = std::filesystem;
using testing::RunDevo;

int Lines(const fs::path& p) {
  std::ifstream in(p);
  int n = 0;
  for (std::string l; std::getline(in, l);) n += l.empty() ? 0 : 1;
  return n;
}

TEST(FaultInjection, ARunSurvivesEveryFaultAndKeepsItsAccuracy) {
  testing::TempDir dir;
  const std::string faults = "black@8,freeze@12-14,corrupt@18,exposure@22-24,blur@28,corrupt@33";
  // 320x96, the bundled model's own resolution, and one sample a pixel, to keep the test short
  // under ASan too (three syntheses at --supersample 2 took 135 s of it there).
  const std::string synth = " --frames 40 --seed 101 --width 320 --height 96 --supersample 1";
  ASSERT_EQ(RunDevo("synth --out " + (dir / "clean").string() + synth).code, 0);
  const auto made =
      RunDevo("synth --out " + (dir / "faulty").string() + synth + " --faults " + faults);
  ASSERT_EQ(made.code, 0) << made.output;
  auto run = [&](const std::string& data, const std::string& extra) {
    return RunDevo("run --sequence " + (dir / data / "sequences" / "00").string() + " --gt " +
                   (dir / data / "poses" / "00.txt").string() + " --out " +
                   (dir / ("run_" + data)).string() + extra);
  };
  const auto clean = run("clean", "");
  ASSERT_EQ(clean.code, 0) << clean.output;
  // By default an unreadable frame stops the run (exit 2) with its state written: frames 0..17,
  // the blank and the static ones among them. With the file mended, --resume goes on to the
  // bytes of a run that never stopped.
  const auto stopped = run("faulty", "");
  EXPECT_EQ(stopped.code, 2) << stopped.output;
  EXPECT_NE(stopped.output.find("000018.png"), std::string::npos) << stopped.output;
  const std::string mended = "black@8,freeze@12-14,exposure@22-24,blur@28,corrupt@33";
  ASSERT_EQ(
      RunDevo("synth --out " + (dir / "mended").string() + synth + " --faults " + mended).code, 0);
  const char* const cameras[] = {"image_2", "image_0"};
  const auto frame18 = [&](const std::string& data, const char* camera) {
    return dir / data / "sequences/00" / camera / "000018.png";
  };
  for (const char* camera : cameras) {
    fs::copy_file(frame18("faulty", camera), dir / (std::string("cut_") + camera + ".png"));
    fs::copy_file(frame18("mended", camera), frame18("faulty", camera),
                  fs::copy_options::overwrite_existing);
  }
  const auto resumed = run("faulty", " --on-bad-frame skip --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  ASSERT_EQ(run("mended", " --on-bad-frame skip").code, 0);
  const auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(dir / "run_faulty" / "trajectory.txt"),
            slurp(dir / "run_mended" / "trajectory.txt"));
  // Now with the file broken again (its cut bytes put back: a synthesis costs most of this
  // test under ASan), from the start, skipping what cannot be read.
  fs::remove_all(dir / "run_faulty");
  for (const char* camera : cameras) {
    fs::copy_file(dir / (std::string("cut_") + camera + ".png"), frame18("faulty", camera),
                  fs::copy_options::overwrite_existing);
  }
  const auto skipped = run("faulty", " --on-bad-frame skip");
  ASSERT_EQ(skipped.code, 0) << skipped.output;

  const auto summary = [&](const std::string& data) {
    return nlohmann::json::parse(std::ifstream(dir / ("run_" + data) / "summary.json"));
  };
  const auto c = summary("clean"), f = summary("faulty");
  EXPECT_EQ(Lines(dir / "run_faulty" / "trajectory.txt"), 40);
  EXPECT_EQ(f.at("skipped_frames"), nlohmann::json({18, 33}));     // the unreadable files
  EXPECT_EQ(f.at("blank_frames"), nlohmann::json({8}));            // the black frame
  EXPECT_EQ(f.at("static_frames"), nlohmann::json({12, 13, 14}));  // the camera standing
  EXPECT_EQ(c.at("blank_frames").size() + c.at("static_frames").size(), 0u);
  const double clean_ate = c.at("eval").at("ate_rmse_m").at("refined").get<double>();
  const double faulty_ate = f.at("eval").at("ate_rmse_m").at("refined").get<double>();
  std::printf("ATE (sim3): clean %.4f m, with faults %.4f m (%.2fx)\n", clean_ate, faulty_ate,
              faulty_ate / clean_ate);
  // Measured with the stage-4 model 0.042 m clean, 0.066 m with the faults (1.56x: six of 40
  // frames are lost, blank, frozen, blurred or mis-exposed). With the stage-2 model 0.094 /
  // 0.064 m (seeds 105 / 106: 0.083 / 0.065 and 0.044 / 0.056 m). Before blank and static
  // frames were recognised, 0.69 m at 640x192: more than 7x the clean run's.
  EXPECT_LT(faulty_ate, 2.0 * clean_ate);
  EXPECT_LT(faulty_ate, 0.1);
}

}  // namespace
}  // namespace devo
