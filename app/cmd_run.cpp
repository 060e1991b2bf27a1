// `devo run`: the odometry pipeline on one sequence (app/run_pipeline.h), or on several
// sequences of a KITTI odometry root one after the other with the pooled report.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "app/commands.h"
#include "app/eval_command.h"
#include "app/run_pipeline.h"
#include "app/source_tree.h"
#include "core/common/error.h"
#include "core/io/trajectory_io.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

void PrintResult(const RunResult& r, const fs::path& out) {
  std::printf("run: %zu frames in %.1f s (%.2f frames/s); outputs in %s\n", r.frames, r.seconds,
              r.fps, out.c_str());
  if (r.evaluated) {
    std::printf(
        "ATE (sim3) %.3f m refined vs %.3f m raw chain; RPE(1) %.4f m / %.4f deg "
        "refined vs %.4f m / %.4f deg raw\n",
        r.ate_refined_m, r.ate_raw_m, r.rpe_t_refined_m, r.rpe_r_refined_deg, r.rpe_t_raw_m,
        r.rpe_r_raw_deg);
  }
}

// Every sequence of `seqs` under the KITTI odometry root into out/NN/; the refined
// trajectories gathered in out/trajectories/NN.txt and, where the root has poses/NN.txt for
// every one, the pooled devkit report (out/eval.txt, out/eval.json), as papers report 09+10.
void RunSequences(const RunArgs& base, const fs::path& root, const std::vector<std::string>& seqs) {
  if (!fs::is_directory(root / "sequences")) {
    throw IoError(root, 0, "not a KITTI odometry root (no sequences/ folder)");
  }
  for (const auto& s : seqs) {
    if (!fs::is_directory(root / "sequences" / s)) {
      throw IoError(root / "sequences" / s, 0, "sequence folder not found");
    }
  }
  bool all_poses = true;
  for (const auto& s : seqs) {
    RunArgs a = base;
    a.sequence = root;
    a.seq = s;
    a.out = base.out / s;
    const fs::path gt = root / "poses" / (s + ".txt");
    if (fs::exists(gt)) {
      a.gt = gt;
    } else {
      all_poses = false;
    }
    std::printf("== sequence %s\n", s.c_str());
    const RunResult r = RunPipeline(a);
    PrintResult(r, a.out);
    // The devkit's layout: one NN.txt per sequence in one folder.
    WriteTrajectory(base.out / "trajectories" / (s + ".txt"),
                    ReadTrajectory(a.out / "trajectory.txt"), TrajectoryFormat::kKitti);
  }
  if (!all_poses) {
    std::printf("no pooled report: %s/poses lacks some of the sequences' ground truth\n",
                root.c_str());
    return;
  }
  EvalCommandOptions eo;
  eo.gt_dir = root / "poses";
  eo.est_dir = base.out / "trajectories";
  eo.seqs = seqs;
  eo.json_path = base.out / "eval.json";
  eo.text_path = base.out / "eval.txt";
  eo.eval.align = AlignMode::kSim3;
  std::printf("== pooled over %zu sequences (sim3 alignment per sequence)\n", seqs.size());
  RunEvalCommand(eo);
}

}  // namespace

void RegisterRun(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto kitti_root = std::make_shared<fs::path>();
  auto seqs = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Visual odometry on a sequence: DevNet depth and pose, every frame tracked directly "
      "against the newest keyframe, a Ceres sliding window with free inverse depths and "
      "marginalisation, OctoMap/point-cloud map, KITTI trajectory and error report");
  auto* sequence =
      cmd->add_option("--sequence", a->sequence,
                      "Sequence folder (KITTI odometry layout), or a dataset root with --seq");
  cmd->add_option("--seq", a->seq, "Sequence id under a dataset root (e.g. 09)");
  auto* root = cmd->add_option("--kitti-root", *kitti_root,
                               "KITTI odometry root: run the sequences of --seqs one after the "
                               "other into OUT/NN/ and write the pooled report OUT/eval.txt");
  cmd->add_option("--seqs", *seqs, "Sequences under --kitti-root, e.g. 09,10")
      ->delimiter(',')
      ->needs(root);
  sequence->excludes(root);
  cmd->add_option("--model", a->model,
                  "Model folder (meta.json, model.pt); default: the bundled "
                  "models/devnet_r18_k24_96x320");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--gt", a->gt, "Ground-truth poses (KITTI): writes eval.txt/json and plots");
  cmd->add_option("--config", a->config,
                  "YAML run config (every key and its default: configs/default.yaml)");
  cmd->add_option("--camera-height", a->camera_height,
                  "Metric scale from the camera's height above the road in metres (KITTI: "
                  "1.65), or auto (a synthetic sequence's own): road planes fitted to the "
                  "keyframes' depth, their running median ratio scales depth and translation");
  cmd->add_option("--max-frames", a->max_frames, "Process only the first N frames");
  cmd->add_option("--on-bad-frame", a->on_bad_frame,
                  "A frame that cannot be read: stop (the state is saved first: fix it and "
                  "--resume) or skip (its pose interpolated, listed in summary.json)")
      ->check(CLI::IsMember({"stop", "skip"}))
      ->capture_default_str();
  cmd->add_option("--adapt", a->adapt,
                  "off, or online: a worker fine-tunes the networks on the sequence's recent "
                  "frames with the training objective while the run goes, and the tracker swaps "
                  "the new weights in every adapt.every_frames frames (deterministic, resumable; "
                  "its figures follow another protocol than the paper's)")
      ->check(CLI::IsMember({"off", "online"}));
  cmd->add_flag("--resume", a->resume,
                "Continue a stopped run from its last saved state (SIGINT/SIGTERM save it after "
                "the current frame, with the trajectory so far, and exit 130/143)");
  cmd->callback([a, kitti_root, seqs] {
    if (a->model.empty()) a->model = BundledModel();
    if (!kitti_root->empty()) {
      if (seqs->empty()) throw ConfigError("--seqs", 0, "--kitti-root needs --seqs (e.g. 09,10)");
      if (!a->gt.empty())
        throw ConfigError("--gt", 0, "with --kitti-root the poses come from ROOT/poses");
      RunSequences(*a, *kitti_root, *seqs);
      return;
    }
    if (a->sequence.empty()) {
      throw ConfigError("--sequence", 0, "give --sequence (or --kitti-root with --seqs)");
    }
    PrintResult(RunPipeline(*a), a->out);
  });
}

}  // namespace devo::app
