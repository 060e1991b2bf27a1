#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <map>

#include "app/commands.h"
#include "app/eval_command.h"
#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/eval/plots.h"
#include "core/eval/report.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

// Ground truth of sequence NN in DIR: DIR/NN.txt, or DIR/poses/NN.txt for a KITTI root.
fs::path GroundTruthIn(const fs::path& dir, const std::string& seq) {
  for (const fs::path& p : {dir / (seq + ".txt"), dir / "poses" / (seq + ".txt")}) {
    if (fs::exists(p)) return p;
  }
  throw IoError(dir / (seq + ".txt"), 0, fmt::format("no ground truth for sequence {}", seq));
}

std::vector<std::string> SequencesIn(const fs::path& est_dir) {
  std::vector<std::string> seqs;
  for (const auto& entry : fs::directory_iterator(est_dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".txt") {
      seqs.push_back(entry.path().stem().string());
    }
  }
  std::sort(seqs.begin(), seqs.end());
  if (seqs.empty()) throw IoError(est_dir, 0, "no .txt trajectories in folder");
  return seqs;
}

void CheckPositive(double v, const char* name) {
  if (!(v > 0.0)) throw ConfigError(name, 0, fmt::format("must be positive, got {}", v));
}

}  // namespace

void RunEvalCommand(const EvalCommandOptions& o) {
  std::vector<std::pair<std::string, std::pair<fs::path, fs::path>>> jobs;  // name, (gt, est)
  const bool multi = !o.est_dir.empty() || !o.gt_dir.empty();
  if (multi) {
    if (o.est_dir.empty() || o.gt_dir.empty()) {
      throw ConfigError("--gt-dir/--est-dir", 0, "give both --gt-dir and --est-dir");
    }
    if (!fs::is_directory(o.est_dir)) throw IoError(o.est_dir, 0, "folder not found");
    if (!fs::is_directory(o.gt_dir)) throw IoError(o.gt_dir, 0, "folder not found");
    const std::vector<std::string> seqs = o.seqs.empty() ? SequencesIn(o.est_dir) : o.seqs;
    for (const auto& s : seqs) {
      jobs.push_back({s, {GroundTruthIn(o.gt_dir, s), o.est_dir / (s + ".txt")}});
    }
  } else {
    if (o.gt.empty() || o.est.empty()) {
      throw ConfigError("--gt/--est", 0, "give --gt and --est, or --gt-dir and --est-dir");
    }
    jobs.push_back({o.name.empty() ? o.est.stem().string() : o.name, {o.gt, o.est}});
  }
  CheckPositive(o.eval.max_time_diff_s, "--max-time-diff");
  if (o.eval.rpe_delta_frames < 1) throw ConfigError("--rpe-delta", 0, "must be at least 1 frame");
  if (o.eval.snippet_frames < 2) throw ConfigError("--snippet", 0, "must be at least 2 frames");
  if (o.eval.kitti.step_frames < 1) throw ConfigError("--step-frames", 0, "must be at least 1");
  if (o.eval.kitti.lengths_m.empty()) throw ConfigError("--segment-lengths", 0, "no length given");
  for (const double l : o.eval.kitti.lengths_m) CheckPositive(l, "--segment-lengths");

  std::vector<SequenceEvaluation> results;
  for (const auto& [name, files] : jobs) {
    const Trajectory gt = ReadTrajectory(files.first, o.gt_format);
    const Trajectory est = ReadTrajectory(files.second, o.est_format);
    results.push_back(EvaluateSequence(gt, est, o.eval, name));
  }

  std::string text;
  for (const auto& r : results) text += SequenceReportText(r);
  const KittiSummary pooled = PoolKitti(results, o.eval.kitti);
  if (multi) text += PooledReportText(results, pooled);
  if (!o.quiet) std::fputs(text.c_str(), stdout);
  if (!o.text_path.empty()) WriteFileAtomically(o.text_path, text);
  if (!o.json_path.empty()) {
    WriteFileAtomically(o.json_path, multi ? MultiReportJson(results, pooled)
                                           : SequenceReportJson(results.front()));
  }
  if (!o.plot_dir.empty()) {
    for (const auto& r : results) WriteEvaluationPlots(o.plot_dir, r);
    if (multi) WriteKittiBinPlots(o.plot_dir, "pooled", pooled);
  }
}

void RegisterEval(CLI::App& app) {
  auto opts = std::make_shared<EvalCommandOptions>();
  auto align = std::make_shared<std::string>("none");
  auto precision = std::make_shared<std::string>("float");
  auto est_format = std::make_shared<std::string>("auto");
  auto gt_format = std::make_shared<std::string>("auto");
  auto lengths = std::make_shared<std::vector<double>>();

  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Trajectory error of an estimate against ground truth: KITTI devkit t_err/r_err, ATE, RPE, "
      "snippet ATE");
  cmd->add_option("--gt", opts->gt, "Ground-truth trajectory (KITTI 12/13 numbers a line, or TUM)");
  cmd->add_option("--est", opts->est, "Estimated trajectory (KITTI, indexed KITTI, or TUM)");
  cmd->add_option("--gt-dir", opts->gt_dir,
                  "Folder of ground truths NN.txt (or a KITTI root holding poses/NN.txt)");
  cmd->add_option("--est-dir", opts->est_dir, "Folder of estimates NN.txt, one per sequence");
  cmd->add_option("--seqs", opts->seqs,
                  "Sequences to evaluate with --est-dir, e.g. 09,10 (default: all)")
      ->delimiter(',');
  cmd->add_option("--name", opts->name,
                  "Sequence name for one pair (default: the estimate's file stem)");
  cmd->add_option("--align", *align, "Alignment of the estimate before every metric")
      ->check(CLI::IsMember({"none", "se3", "sim3", "scale"}))
      ->capture_default_str();
  cmd->add_option("--precision", *precision,
                  "KITTI metric arithmetic: float (exactly the devkit) or double")
      ->check(CLI::IsMember({"float", "double"}))
      ->capture_default_str();
  cmd->add_option("--segment-lengths", *lengths,
                  "KITTI segment lengths in metres, e.g. 10,20,30,40,50 for short sequences "
                  "(NON-STANDARD; default the devkit's 100..800)")
      ->delimiter(',');
  cmd->add_option("--step-frames", opts->eval.kitti.step_frames, "Frames between segment starts")
      ->capture_default_str();
  cmd->add_option("--rpe-delta", opts->eval.rpe_delta_frames, "RPE frame distance")
      ->capture_default_str();
  cmd->add_option("--snippet", opts->eval.snippet_frames, "Snippet ATE length in frames")
      ->capture_default_str();
  cmd->add_option("--max-time-diff", opts->eval.max_time_diff_s,
                  "Largest timestamp difference (s) when TUM files are matched by time")
      ->capture_default_str();
  cmd->add_option("--format", *est_format, "Format of the estimate")
      ->check(CLI::IsMember({"auto", "kitti", "kitti-indexed", "tum"}))
      ->capture_default_str();
  cmd->add_option("--gt-format", *gt_format, "Format of the ground truth")
      ->check(CLI::IsMember({"auto", "kitti", "kitti-indexed", "tum"}))
      ->capture_default_str();
  cmd->add_option("--plot", opts->plot_dir, "Write devkit-style PNG plots into this folder");
  cmd->add_option("--json", opts->json_path, "Write every number as JSON to this file");
  cmd->add_option("--report", opts->text_path, "Also write the printed table to this file");
  cmd->add_flag("-q,--quiet", opts->quiet, "Do not print the table");

  cmd->callback([=] {
    EvalCommandOptions o = *opts;
    o.eval.align = ParseAlignMode(*align);
    o.eval.kitti.precision = *precision == "double" ? Precision::kDouble : Precision::kFloat;
    if (!lengths->empty()) o.eval.kitti.lengths_m = *lengths;
    o.est_format = ParseTrajectoryFormat(*est_format);
    o.gt_format = ParseTrajectoryFormat(*gt_format);
    RunEvalCommand(o);
  });
}

}  // namespace devo::app
