// `devo calibrate`: a model's metres per network unit from images with ground-truth depth (its
// training sequences, or KITTI raw with LiDAR): the median over images of each image's ratio
// median(truth) / median(prediction), written into the model's meta.json with how it was found.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/commands.h"
#include "app/depth_items.h"
#include "core/common/error.h"
#include "core/common/progress.h"
#include "core/eval/depth_metrics.h"
#include "core/net/depth_pose_model.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterCalibrate(CLI::App& app) {
  struct Args {
    fs::path model, data;
    std::string split;
    std::vector<std::string> seqs;
    int every = 10, threads = 2;
    bool dry_run = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "A model's metric scale (metres per network unit) from images with ground-truth depth, "
      "written into its meta.json (use the model's training data, not the data you report on)");
  cmd->add_option("--model", a->model, "Model folder (its meta.json is rewritten)")->required();
  cmd->add_option("--data", a->data,
                  "Synthetic root (sequences/NN with depth_2/) or KITTI raw root (projected "
                  "Velodyne depth)")
      ->required();
  cmd->add_option("--split", a->split, "KITTI raw split file (default: every frame with depth)");
  cmd->add_option("--seqs", a->seqs, "Synthetic sequences (default: all)")->delimiter(',');
  cmd->add_option("--every", a->every, "Every N-th synthetic frame")->capture_default_str();
  cmd->add_option("--threads", a->threads, "LibTorch threads")->capture_default_str();
  cmd->add_flag("--dry-run", a->dry_run, "Print the scale without writing meta.json");
  cmd->callback([a] {
    const std::vector<DepthItem> items = DepthItems(a->data, a->split, a->seqs, a->every);
    DepthPoseModel model = DepthPoseModel::Load(a->model, {a->threads});
    model.OverrideMetresPerUnit(1.0);  // network units, whatever meta.json says now
    DepthEvalOptions options;
    options.median_scaling = true;
    options.garg_crop = !fs::is_directory(a->data / "sequences");  // the Eigen crop on KITTI
    std::vector<double> ratios;
    Progress progress("images", items.size());
    for (const auto& item : items) {
      const cv::Mat gt = item.depth();
      const DepthErrors e =
          ComputeDepthErrors(gt, model.PredictDepth(item.image(), item.camera).depth_m, options);
      if (e.images > 0 && e.median_scale > 0 && std::isfinite(e.median_scale)) {
        ratios.push_back(e.median_scale);
      }
      progress.Advance();
    }
    progress.Finish();
    if (ratios.empty()) throw IoError(a->data, 0, "no image with valid ground-truth depth");
    std::sort(ratios.begin(), ratios.end());
    const auto at = [&](double q) {
      return ratios[static_cast<size_t>(std::lround(q * static_cast<double>(ratios.size() - 1)))];
    };
    const double scale = at(0.5);
    const std::string source = fmt::format(
        "devo calibrate: median over {} images of {} (every {}{}) of median(truth) / "
        "median(prediction); quartiles {:.4g}..{:.4g}",
        ratios.size(), a->data.filename().empty() ? a->data.string() : a->data.filename().string(),
        a->every, a->seqs.empty() ? "" : fmt::format(", sequences {}", fmt::join(a->seqs, ",")),
        at(0.25), at(0.75));
    std::printf("calibrate: %.4f metres per network unit (quartiles %.4f..%.4f over %zu images)\n",
                scale, at(0.25), at(0.75), ratios.size());
    if (a->dry_run) return;
    DepthPoseModel::WriteScale(a->model, scale, source);
    std::printf("calibrate: wrote metres_per_unit into %s\n", (a->model / "meta.json").c_str());
  });
}

}  // namespace devo::app
