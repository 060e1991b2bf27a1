// PNG plots like the KITTI devkit's, drawn with PLplot (cairo driver): the bird's-eye (x, z)
// path of ground truth and estimate, and t_err / r_err against path length and speed.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/eval/evaluate.h"

namespace devo {

/// Writes `<name>_path.png` (x-z path) and, where the summary has bins, `<name>_tl.png`,
/// `<name>_rl.png` (errors against length) and `<name>_tv.png`, `<name>_rv.png` (against
/// speed, km/h) into `dir`, each through a temporary file. Returns the files written.
std::vector<std::filesystem::path> WriteEvaluationPlots(const std::filesystem::path& dir,
                                                        const SequenceEvaluation& evaluation);

/// The per-length and per-speed plots of a pooled summary (`<name>_tl.png`, ...).
std::vector<std::filesystem::path> WriteKittiBinPlots(const std::filesystem::path& dir,
                                                      const std::string& name,
                                                      const KittiSummary& summary);

}  // namespace devo
