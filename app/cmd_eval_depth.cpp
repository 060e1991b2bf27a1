// `devo eval-depth`: the Eigen depth protocol (core/eval/depth_metrics.h) for a model on KITTI
// raw (projected Velodyne PNGs; a split file or every frame that has one) or on synthetic
// sequences (their exact depth_2 maps).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/camera_height.h"
#include "app/commands.h"
#include "app/depth_items.h"
#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/progress.h"
#include "core/eval/depth_metrics.h"
#include "core/net/depth_pose_model.h"
#include "core/odometry/camera_height_scale.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterEvalDepth(CLI::App& app) {
  struct Args {
    fs::path model, data, json;
    std::string split;
    std::vector<std::string> seqs;
    int every = 1, threads = 2;
    DepthEvalOptions eval;
    bool no_median = false, no_crop = false, constant = false;
    double camera_height = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "eval-depth", "Depth errors (Eigen protocol: Garg crop, median scaling, 80 m cap)");
  cmd->add_option("--model", a->model, "Model folder")->required();
  cmd->add_option("--data", a->data,
                  "KITTI raw root (projected Velodyne depth) or a synthetic root (sequences/NN "
                  "with depth_2/)")
      ->required();
  cmd->add_option("--split", a->split,
                  "KITTI raw split file (default: every frame with a projected depth PNG)");
  cmd->add_option("--seqs", a->seqs, "Synthetic sequences (default: all)")->delimiter(',');
  cmd->add_option("--every", a->every, "Evaluate every N-th synthetic frame")
      ->capture_default_str();
  cmd->add_option("--max-depth", a->eval.max_depth_m, "Depth cap (m)")->capture_default_str();
  cmd->add_flag("--no-median-scaling", a->no_median,
                "No per-image scaling from the ground truth: the model's own metric scale "
                "(meta.json metres_per_unit), or --camera-height's");
  cmd->add_option("--camera-height", a->camera_height,
                  "Scale each image by the camera's height above the road (m, KITTI 1.65): the "
                  "road plane fitted to its lower-image depth, the camera taken as level; implies "
                  "--no-median-scaling");
  cmd->add_flag("--no-crop", a->no_crop, "Evaluate the whole image (no Garg crop)");
  cmd->add_option("--threads", a->threads, "LibTorch threads")->capture_default_str();
  cmd->add_option("--json", a->json, "Write the errors as JSON");
  cmd->add_flag("--constant-baseline", a->constant,
                "Evaluate a constant-depth prediction instead of the model (with median scaling: "
                "each image's median ground-truth depth everywhere), the baseline to beat");
  cmd->callback([a] {
    if (a->camera_height < 0) throw ConfigError("--camera-height", 0, "must be positive");
    DepthEvalOptions options = a->eval;
    options.median_scaling = !a->no_median && a->camera_height <= 0;
    options.garg_crop = !a->no_crop;
    const DepthPoseModel model = DepthPoseModel::Load(a->model, {a->threads});
    const std::vector<DepthItem> items = DepthItems(a->data, a->split, a->seqs, a->every);
    std::vector<DepthErrors> per_image;
    // With --camera-height: each image's plane scale, or (no plane) the median of the others',
    // so those images wait (few: a plane is found in most road images).
    std::vector<DepthPrediction> predictions;
    std::vector<double> plane_scales;
    std::vector<size_t> without_plane;
    Progress progress("images", items.size());
    std::vector<cv::Mat> truths;
    for (size_t i = 0; i < items.size(); ++i) {
      const auto& item = items[i];
      const cv::Mat image = item.image();
      const cv::Mat gt = item.depth();
      if (gt.size() != image.size()) {
        throw IoError(a->data, 0, "a ground-truth depth map differs in size from its image");
      }
      if (a->constant) {
        per_image.push_back(
            ComputeDepthErrors(gt, cv::Mat(gt.size(), CV_32F, cv::Scalar(10.0)), options));
      } else if (a->camera_height > 0) {
        DepthPrediction p = model.PredictDepth(image, item.camera);
        const GroundPlane plane = FitGroundPlaneToDepth(p.depth_m, p.uncertainty_m, item.camera);
        if (plane.found) {
          plane_scales.push_back(a->camera_height / plane.height);
          per_image.push_back(ComputeDepthErrors(gt, p.depth_m * plane_scales.back(), options));
        } else {  // scored once the others' scales are known
          without_plane.push_back(i);
          predictions.push_back(std::move(p));
          truths.push_back(gt);
        }
      } else {
        const DepthPrediction p = model.PredictDepth(image, item.camera);
        per_image.push_back(ComputeDepthErrors(gt, p.depth_m, options));
      }
      progress.Advance();
    }
    double fallback_scale = 1.0;
    if (a->camera_height > 0) {
      std::vector<double> found = plane_scales;
      if (found.empty()) {
        throw IoError(a->data, 0,
                      "--camera-height: no road plane found in any image, so none can be scaled "
                      "by it");
      }
      std::nth_element(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(found.size() / 2),
                       found.end());
      fallback_scale = found[found.size() / 2];
      if (!without_plane.empty()) {
        std::printf(
            "camera height: no road plane in %zu of %zu images; those take the median "
            "scale of the others (%.3f)\n",
            without_plane.size(), items.size(), fallback_scale);
      }
      for (size_t i = 0; i < predictions.size(); ++i) {
        per_image.push_back(
            ComputeDepthErrors(truths[i], predictions[i].depth_m * fallback_scale, options));
      }
    }
    progress.Finish();
    const DepthErrors e = PoolDepthErrors(per_image);
    std::printf("%s", FormatDepthErrors(e).c_str());
    if (!a->json.empty()) {
      const nlohmann::json j{{"abs_rel", e.abs_rel},
                             {"sq_rel", e.sq_rel},
                             {"rmse", e.rmse},
                             {"rmse_log", e.rmse_log},
                             {"a1", e.a1},
                             {"a2", e.a2},
                             {"a3", e.a3},
                             {"images", e.images},
                             {"pixels", e.pixels},
                             {"median_scaling", options.median_scaling},
                             {"metres_per_unit", model.metres_per_unit()},
                             {"camera_height_m", a->camera_height},
                             {"images_without_plane", without_plane.size()},
                             {"median_scale_mean", e.median_scale},
                             {"median_scale_std", e.median_scale_std},
                             {"garg_crop", options.garg_crop},
                             {"max_depth_m", options.max_depth_m},
                             {"model", a->constant ? std::string("constant") : a->model.string()},
                             {"data", a->data.string()}};
      WriteFileAtomically(a->json, j.dump(2) + "\n");
    }
  });
}

}  // namespace devo::app
