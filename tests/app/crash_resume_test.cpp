// Crash safety: `devo run` and `devo train` killed with SIGKILL mid-way leave every output
// either absent or complete, and --resume then finishes with exactly the result of an
// uninterrupted run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "tests/support/build_paths.h"
#include "tests/support/devo_process.h"
#include "tests/support/temp_dir.h"
#include "tests/support/train_log.h"

namespace devo {
namespace {
namespace fs = std::filesystem;

// What the last Devo() call printed (its last lines), for failure messages.
std::string last_output;

int Devo(const std::string& args) {
  const fs::path log =
      fs::temp_directory_path() / ("devo_test_" + std::to_string(getpid()) + ".log");
  const std::string cmd =
      std::string("'") + testing::DevoBinary() + "' " + args + " >'" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  last_output = fs::exists(log) ? testing::Slurp(log) : "";
  if (last_output.size() > 2000) last_output = last_output.substr(last_output.size() - 2000);
  fs::remove(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

using testing::Slurp;

// Starts devo with `args`, waits until `marker` exists (and `extra_s` more), then sends it
// `sig`. Returns false when the process ended before the marker appeared; `status` gets the
// wait status.
bool SignalWhen(const std::vector<std::string>& args, const fs::path& marker, double extra_s,
                int sig, int* status_out) {
  testing::DevoProcess devo(args, "/dev/null");
  if (!devo.started()) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  bool seen = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (devo.Finished()) return false;  // finished first
    if (fs::exists(marker)) {
      seen = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (seen) std::this_thread::sleep_for(std::chrono::duration<double>(extra_s));
  devo.Signal(sig);
  devo.Wait(1e9);
  *status_out = devo.status();
  return seen;
}

bool KillWhen(const std::vector<std::string>& args, const fs::path& marker, double extra_s) {
  int status = 0;
  return SignalWhen(args, marker, extra_s, SIGKILL, &status) && WIFSIGNALED(status);
}

size_t Lines(const std::string& text) {
  return static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
}

// A temporary file of an atomic write (".name.tmp-<pid>-<n>.ext").
bool IsTemporary(const fs::path& p) {
  const std::string name = p.filename().string();
  return !name.empty() && name[0] == '.' && name.find(".tmp-") != std::string::npos;
}

size_t Temporaries(const fs::path& dir) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += IsTemporary(e.path()) ? 1 : 0;
  return n;
}

// No file under `dir` is a half-written JSON or trajectory. A temporary file is not looked
// at: a SIGKILL in the middle of an atomic write leaves one (its target is whole), and the
// resumed run removes it.
void ExpectNoHalfFiles(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || IsTemporary(e.path())) continue;
    if (e.path().extension() == ".json" || e.path().extension() == ".jsonl") {
      std::istringstream in(Slurp(e.path()));
      std::string line;
      if (e.path().extension() == ".json") {
        EXPECT_TRUE(nlohmann::json::accept(Slurp(e.path()))) << e.path();
      } else {
        while (std::getline(in, line)) {
          EXPECT_TRUE(nlohmann::json::accept(line)) << e.path();
        }
      }
    }
    if (e.path().filename() == "trajectory.txt") {
      std::istringstream in(Slurp(e.path()));
      std::string line;
      while (std::getline(in, line)) {
        std::istringstream ls(line);
        double v;
        int n = 0;
        while (ls >> v) ++n;
        EXPECT_EQ(n, 12) << "truncated line in " << e.path();
      }
    }
  }
}

// What the run tests share under `dir`: a synthetic sequence (`frames` frames of seed `seed`,
// 320x96) in data/, a small untrained model in model/, and run.yaml: `extra` keys, then a
// small window, one pyramid level and a sparse map.
void MakeRunInputs(const fs::path& dir, int frames, int seed, const std::string& extra) {
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() + " --frames " + std::to_string(frames) +
                 " --seed " + std::to_string(seed) + " --width 320 --height 96 --supersample 1"),
            0);
  ASSERT_EQ(Devo("init-model --out " + (dir / "model").string() +
                 " --height 64 --width 192 --planes 8 --seed 2"),
            0);
  std::ofstream(dir / "run.yaml") << extra
                                  << "window: 4\nwork_width: 320\n"
                                     "refine:\n  max_iterations: 3\n  pyramid_levels: 1\n"
                                     "map:\n  pixel_step: 8\n";
}

// The arguments of `devo run` on MakeRunInputs' files in `dir`, with `extra` ones, into
// dir/out (the last argument).
std::vector<std::string> RunArgs(const fs::path& dir, const std::vector<std::string>& extra,
                                 const std::string& out) {
  std::vector<std::string> args{"run",
                                "--sequence",
                                (dir / "data" / "sequences" / "00").string(),
                                "--model",
                                (dir / "model").string(),
                                "--config",
                                (dir / "run.yaml").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  args.push_back("--out");
  args.push_back((dir / out).string());
  return args;
}

// That run stopped by SIGTERM once it has saved a state: it must finish the frame in hand and
// exit 143.
void RunStoppedBySigterm(const fs::path& dir, const std::vector<std::string>& extra,
                         const std::string& out) {
  const std::vector<std::string> args = RunArgs(dir, extra, out);
  int status = 0;
  ASSERT_TRUE(SignalWhen(args, dir / out / "state.json", 0.1, SIGTERM, &status))
      << "the run ended before it could be stopped";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143);
}

TEST(CrashResume, RunKilledThenResumedEqualsUninterrupted) {
  devo::testing::TempDir dir;
  ASSERT_NO_FATAL_FAILURE(MakeRunInputs(dir.path(), 80, 3, "checkpoint_every: 3\n"));
  const std::string common = "--sequence " + (dir / "data" / "sequences" / "00").string() +
                             " --model " + (dir / "model").string() + " --config " +
                             (dir / "run.yaml").string();
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "whole").string()), 0);
  const std::string whole = Slurp(dir / "whole" / "trajectory.txt");
  ASSERT_FALSE(whole.empty());
  // The refinement overlapping the next frame's network (the default) gives exactly what the
  // two one after the other give (same LibTorch threads: the automatic count is 1 here).
  std::ofstream(dir / "sequential.yaml") << "checkpoint_every: 3\nwindow: 4\nwork_width: 320\n"
                                            "threads: 1\nrefine:\n  max_iterations: 3\n"
                                            "  pyramid_levels: 1\n  overlap: false\n"
                                            "map:\n  pixel_step: 8\n";
  ASSERT_EQ(Devo("run --sequence " + (dir / "data" / "sequences" / "00").string() + " --model " +
                 (dir / "model").string() + " --config " + (dir / "sequential.yaml").string() +
                 " --out " + (dir / "sequential").string()),
            0);
  EXPECT_EQ(Slurp(dir / "sequential" / "trajectory.txt"), whole);

  std::vector<std::string> args = RunArgs(dir.path(), {}, "killed");
  ASSERT_TRUE(KillWhen(args, dir / "killed" / "state.json", 0.1))
      << "the run ended before it could be killed";
  EXPECT_FALSE(fs::exists(dir / "killed" / "trajectory.txt"));  // only written at the end
  ExpectNoHalfFiles(dir / "killed");
  EXPECT_EQ(Devo("run " + common + " --out " + (dir / "killed").string()), 2)
      << "an existing run needs --resume";
  // As if the kill had come in the middle of a keyframe's PNG (no pid reaches 4194304).
  fs::create_directories(dir / "killed" / "keyframes");
  std::ofstream(dir / "killed" / "keyframes" / ".000001.tmp-4194305-0.png") << "half";
  ASSERT_GE(Temporaries(dir / "killed"), 1u);
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "killed").string() + " --resume"), 0);
  EXPECT_EQ(Slurp(dir / "killed" / "trajectory.txt"), whole);
  EXPECT_EQ(Temporaries(dir / "killed"), 0u) << "the resumed run leaves no temporary behind";
  const auto summary = nlohmann::json::parse(Slurp(dir / "killed" / "summary.json"));
  EXPECT_GT(summary.at("resumed_from").get<int>(), 0);

  // SIGTERM (and SIGINT alike): the frame in hand is finished, the state, the trajectory so
  // far and a partial summary are written, exit 143; --resume gives the same bytes.
  args.back() = (dir / "termed").string();
  int status = 0;
  ASSERT_TRUE(SignalWhen(args, dir / "termed" / "state.json", 0.1, SIGTERM, &status))
      << "the run ended before it could be stopped";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143);
  const auto partial = nlohmann::json::parse(Slurp(dir / "termed" / "summary.json"));
  EXPECT_TRUE(partial.at("partial").get<bool>());
  EXPECT_EQ(partial.at("stopped_by").get<std::string>(), "SIGTERM");
  const size_t done = partial.at("frames_done").get<size_t>();
  EXPECT_GT(done, 0u);
  EXPECT_LT(done, 80u);
  EXPECT_EQ(Lines(Slurp(dir / "termed" / "trajectory.txt")), done);
  ExpectNoHalfFiles(dir / "termed");
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "termed").string() + " --resume"), 0);
  EXPECT_EQ(Slurp(dir / "termed" / "trajectory.txt"), whole);
  const auto resumed = nlohmann::json::parse(Slurp(dir / "termed" / "summary.json"));
  EXPECT_EQ(resumed.at("resumed_from").get<size_t>(), done);
  EXPECT_FALSE(resumed.at("partial").get<bool>());

  // A corrupt frame: exit 2 with the state of the frames before it saved; once the file is
  // back, --resume continues to the same bytes. With --on-bad-frame skip the run completes,
  // one pose a frame, the frame listed.
  const fs::path frame = dir / "data" / "sequences" / "00" / "image_2" / "000030.png";
  const fs::path grey = dir / "data" / "sequences" / "00" / "image_0" / "000030.png";
  const std::string good = Slurp(frame), good_grey = Slurp(grey);
  std::ofstream(frame, std::ios::binary) << good.substr(0, good.size() / 3);  // truncated PNG
  std::ofstream(grey, std::ios::binary) << good_grey.substr(0, good_grey.size() / 3);
  EXPECT_EQ(Devo("run " + common + " --out " + (dir / "bad").string()), 2);
  const auto state = nlohmann::json::parse(Slurp(dir / "bad" / "state.json"));
  EXPECT_EQ(state.at("odometry").at("frames").size(), 30u);
  ASSERT_EQ(Devo("run " + common + " --on-bad-frame skip --out " + (dir / "skipped").string()), 0);
  EXPECT_EQ(Lines(Slurp(dir / "skipped" / "trajectory.txt")), 80u);
  const auto skipped = nlohmann::json::parse(Slurp(dir / "skipped" / "summary.json"));
  EXPECT_EQ(skipped.at("skipped_frames"), nlohmann::json::array({30}));
  std::ofstream(frame, std::ios::binary) << good;
  std::ofstream(grey, std::ios::binary) << good_grey;
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "bad").string() + " --resume"), 0);
  EXPECT_EQ(Slurp(dir / "bad" / "trajectory.txt"), whole);
}

// `--camera-height` with the road alignment (exact depth, so that the points' plane starts it
// and the alignment finds the road): a run stopped by SIGTERM resumes to the same bytes of
// trajectory and the same per-keyframe planes, their sources included.
TEST(CrashResume, CameraHeightRunWithRoadAlignmentResumesExactly) {
  devo::testing::TempDir dir;
  ASSERT_NO_FATAL_FAILURE(MakeRunInputs(
      dir.path(), 40, 7,
      "checkpoint_every: 3\noracle_depth: true\ncamera_height:\n  road_alignment: true\n"));
  const std::string common = "--sequence " + (dir / "data" / "sequences" / "00").string() +
                             " --model " + (dir / "model").string() + " --config " +
                             (dir / "run.yaml").string() + " --camera-height auto";
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "whole").string()), 0);
  const std::string whole = Slurp(dir / "whole" / "trajectory.txt");
  const auto planes = [](const fs::path& run) {
    return nlohmann::json::parse(Slurp(run / "summary.json")).at("camera_height");
  };
  const auto ch = planes(dir / "whole");
  EXPECT_GE(ch.at("keyframes_aligned").get<int>(), ch.at("keyframes").get<int>() / 2) << ch.dump();
  ASSERT_NO_FATAL_FAILURE(RunStoppedBySigterm(dir.path(), {"--camera-height", "auto"}, "termed"));
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "termed").string() + " --resume"), 0);
  EXPECT_EQ(Slurp(dir / "termed" / "trajectory.txt"), whole);
  EXPECT_EQ(planes(dir / "termed").at("keyframes_detail"), ch.at("keyframes_detail"));
  EXPECT_GT(
      nlohmann::json::parse(Slurp(dir / "termed" / "summary.json")).at("resumed_from").get<int>(),
      0);
}

// `devo run --adapt online`: the weights change during the run (the trajectory differs from
// a run without adaptation), the same input gives the same bytes, and a run stopped by SIGTERM
// (an update in flight, keyframes made by weights since replaced) resumes to the same bytes.
TEST(CrashResume, OnlineAdaptiveRunIsDeterministicAndResumesExactly) {
  devo::testing::TempDir dir;
  ASSERT_NO_FATAL_FAILURE(MakeRunInputs(dir.path(), 40, 5,
                                        "checkpoint_every: 5\nadapt:\n  every_frames: 4\n"
                                        "  batch_size: 1\n  lr: 0.001\n  nice: 0\n"));
  const std::string common = "--sequence " + (dir / "data" / "sequences" / "00").string() +
                             " --model " + (dir / "model").string() + " --config " +
                             (dir / "run.yaml").string();
  ASSERT_EQ(Devo("run " + common + " --out " + (dir / "fixed").string()), 0);
  ASSERT_EQ(Devo("run " + common + " --adapt online --out " + (dir / "whole").string()), 0);
  const std::string whole = Slurp(dir / "whole" / "trajectory.txt");
  EXPECT_NE(whole, Slurp(dir / "fixed" / "trajectory.txt")) << "the swaps changed nothing";
  const auto summary = nlohmann::json::parse(Slurp(dir / "whole" / "summary.json"));
  // Swaps at frames 8, 12, ..., 36; none at 40: the update that would start at 36 is not
  // started, since its swap would come after the last frame.
  EXPECT_EQ(summary.at("adapt").at("swaps").get<int>(), 8);
  EXPECT_EQ(summary.at("adapt").at("updates").get<int>(), 8);
  EXPECT_FALSE(summary.contains("adapt") &&
               nlohmann::json::parse(Slurp(dir / "fixed" / "summary.json")).contains("adapt"));
  ASSERT_EQ(Devo("run " + common + " --adapt online --out " + (dir / "again").string()), 0);
  EXPECT_EQ(Slurp(dir / "again" / "trajectory.txt"), whole);

  ASSERT_NO_FATAL_FAILURE(RunStoppedBySigterm(dir.path(), {"--adapt", "online"}, "termed"));
  {
    // The files the saved state names are there (the updates' workers wrote them).
    const auto adapt = nlohmann::json::parse(Slurp(dir / "termed" / "state.json")).at("adapt");
    const auto live = adapt.at("live_update").get<int>();
    const auto applied = adapt.at("applied_updates").get<int>();
    if (live > 0) {
      EXPECT_TRUE(
          fs::exists(dir / "termed" / "adapt" / ("update_" + std::to_string(live) + ".pt")));
    }
    if (applied > 0) {
      EXPECT_TRUE(
          fs::exists(dir / "termed" / "adapt" / ("optimizer_" + std::to_string(applied) + ".pt")));
    }
  }
  ExpectNoHalfFiles(dir / "termed");
  // The state is an adaptive run's: resuming without --adapt online is refused.
  const std::string config = Slurp(dir / "termed" / "config.yaml");
  EXPECT_EQ(Devo("run " + common + " --out " + (dir / "termed").string() + " --resume"), 2);
  EXPECT_EQ(Slurp(dir / "termed" / "config.yaml"), config) << "the refused resume wrote over it";
  ASSERT_EQ(
      Devo("run " + common + " --adapt online --out " + (dir / "termed").string() + " --resume"), 0)
      << last_output;
  EXPECT_EQ(Slurp(dir / "termed" / "trajectory.txt"), whole);
  const auto resumed = nlohmann::json::parse(Slurp(dir / "termed" / "summary.json"));
  EXPECT_GT(resumed.at("resumed_from").get<size_t>(), 0u);
  EXPECT_EQ(resumed.at("adapt").at("swaps").get<int>(), 8);

  // A stop whose last frame is not a keyframe (where a signal lands by chance): frame 8 is
  // corrupt, so the state is saved after frame 7, which follows keyframe 6. The resume reloads
  // frame 7's image for the next prediction; only the window's keyframes have depth saved.
  const fs::path frame = dir / "data" / "sequences" / "00" / "image_2" / "000008.png";
  const fs::path grey = dir / "data" / "sequences" / "00" / "image_0" / "000008.png";
  const std::string good = Slurp(frame), good_grey = Slurp(grey);
  std::ofstream(frame, std::ios::binary) << good.substr(0, good.size() / 3);  // truncated PNG
  std::ofstream(grey, std::ios::binary) << good_grey.substr(0, good_grey.size() / 3);
  const std::string bad = " --adapt online --out " + (dir / "bad").string();
  EXPECT_EQ(Devo("run " + common + bad), 2);
  const auto state = nlohmann::json::parse(Slurp(dir / "bad" / "state.json"));
  ASSERT_EQ(state.at("odometry").at("frames").size(), 8u);
  for (const auto& w : state.at("odometry").at("window")) {
    EXPECT_NE(w.at("frame").get<size_t>(), 7u) << "frame 7 became a keyframe: the case is gone";
  }
  std::ofstream(frame, std::ios::binary) << good;
  std::ofstream(grey, std::ios::binary) << good_grey;
  ASSERT_EQ(Devo("run " + common + bad + " --resume"), 0) << last_output;
  EXPECT_EQ(Slurp(dir / "bad" / "trajectory.txt"), whole);
}

TEST(CrashResume, TrainKilledThenResumedEqualsUninterrupted) {
  devo::testing::TempDir dir;
  ASSERT_EQ(Devo("synth --out " + (dir / "data").string() +
                 " --frames 10 --seed 4 --width 96 --height 64 --supersample 1"),
            0);
  std::ofstream(dir / "train.yaml")
      << "model:\n  height: 64\n  width: 96\n  planes: 8\n  min_depth_m: 1.0\n"
         "  softplus_density: true\noptim:\n  batch_size: 2\n  max_steps: 6\n"
         "  checkpoint_every: 2\n  prefetch: 1\n";
  const std::string common = "train --data " + (dir / "data").string() +
                             " --split odometry --config " + (dir / "train.yaml").string();
  ASSERT_EQ(Devo(common + " --out " + (dir / "whole").string()), 0);
  std::vector<std::string> args{"train",
                                "--data",
                                (dir / "data").string(),
                                "--split",
                                "odometry",
                                "--config",
                                (dir / "train.yaml").string(),
                                "--out",
                                (dir / "killed").string()};
  // Killed the moment the checkpoint pointer appears: its steps must be in the log already.
  ASSERT_TRUE(KillWhen(args, dir / "killed" / "checkpoints" / "latest", 0.0));
  ExpectNoHalfFiles(dir / "killed");
  // The pointer names a complete checkpoint.
  std::string name = Slurp(dir / "killed" / "checkpoints" / "latest");
  while (!name.empty() && name.back() == '\n') name.pop_back();
  for (const char* f : {"meta.json", "model.pt", "optimizer.pt", "state.json"}) {
    EXPECT_TRUE(fs::exists(dir / "killed" / "checkpoints" / name / f)) << f;
  }
  ASSERT_EQ(Devo(common + " --out " + (dir / "killed").string() + " --resume"), 0);
  const auto losses = testing::TrainLosses;
  EXPECT_EQ(losses(dir / "killed" / "train_log.jsonl"), losses(dir / "whole" / "train_log.jsonl"));
  EXPECT_EQ(losses(dir / "whole" / "train_log.jsonl").size(), 6u);
  EXPECT_EQ(Slurp(dir / "killed" / "checkpoints" / "step_00000006" / "state.json"),
            Slurp(dir / "whole" / "checkpoints" / "step_00000006" / "state.json"));
  // (EXPECT_TRUE, not EXPECT_EQ: gtest would diff two 2 MB binaries.)
  const bool same_weights =
      Slurp(dir / "killed" / "model" / "model.pt") == Slurp(dir / "whole" / "model" / "model.pt");
  EXPECT_TRUE(same_weights) << "final model.pt differs";

  // SIGTERM: the step in hand is finished, a checkpoint of it written, exit 143, no final
  // model; --resume ends where the uninterrupted run did.
  args.back() = (dir / "termed").string();
  int status = 0;
  ASSERT_TRUE(SignalWhen(args, dir / "termed" / "train_log.jsonl", 0.0, SIGTERM, &status))
      << "training ended before it could be stopped";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 143);
  EXPECT_FALSE(fs::exists(dir / "termed" / "model" / "model.pt"));
  const size_t before = losses(dir / "termed" / "train_log.jsonl").size();
  EXPECT_GE(before, 1u);
  EXPECT_LT(before, 6u);
  ExpectNoHalfFiles(dir / "termed");
  ASSERT_EQ(Devo(common + " --out " + (dir / "termed").string() + " --resume"), 0);
  EXPECT_EQ(losses(dir / "termed" / "train_log.jsonl"), losses(dir / "whole" / "train_log.jsonl"));
  const bool same_after_term =
      Slurp(dir / "termed" / "model" / "model.pt") == Slurp(dir / "whole" / "model" / "model.pt");
  EXPECT_TRUE(same_after_term) << "final model.pt differs after SIGTERM and --resume";
}

}  // namespace
}  // namespace devo
