// `devo eval` options and runner, shared by the eval and demo subcommands.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/eval/evaluate.h"
#include "core/io/trajectory_io.h"

namespace devo::app {

struct EvalCommandOptions {
  std::filesystem::path gt, est;          // one pair
  std::filesystem::path gt_dir, est_dir;  // or several sequences
  std::vector<std::string> seqs;
  std::string name;  // sequence name for one pair (default: est stem)
  TrajectoryFormat est_format = TrajectoryFormat::kAuto;
  TrajectoryFormat gt_format = TrajectoryFormat::kAuto;
  EvalOptions eval;
  std::filesystem::path plot_dir, json_path, text_path;
  bool quiet = false;
};

/// Reads, evaluates, prints the table (unless quiet) and writes the JSON, text and plots that
/// were asked for. Throws on bad input.
void RunEvalCommand(const EvalCommandOptions& options);

}  // namespace devo::app
