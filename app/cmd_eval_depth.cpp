// `devo eval-depth`: the Eigen depth protocol (core/eval/depth_metrics.h) for a model on KITTI
// raw (projected Velodyne PNGs; a split file or every frame that has one) or on synthetic
// sequences (their exact depth_2 maps).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/progress.h"
#include "core/eval/depth_metrics.h"
#include "core/io/image_io.h"
#include "core/io/kitti_odometry.h"
#include "core/io/kitti_raw.h"
#include "core/net/depth_pose_model.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

struct EvalItem {
  std::function<cv::Mat()> image, depth;
  PinholeCamera camera;
};

std::vector<EvalItem> RawItems(const fs::path& root, const std::string& split) {
  std::vector<KittiRawFrameRef> refs;
  if (!split.empty()) {
    refs = ReadSplitFile(split);
  } else {
    for (const auto& date : fs::directory_iterator(root)) {
      if (!date.is_directory()) continue;
      for (const auto& drive : fs::directory_iterator(date.path())) {
        if (!drive.is_directory() ||
            drive.path().filename().string().find("_sync") == std::string::npos)
          continue;
        const std::string folder =
            (date.path().filename() / drive.path().filename()).generic_string();
        const KittiRawDrive d = KittiRawDrive::Open(drive.path(), 2);
        for (int f : d.frames()) {
          if (d.DepthPath(f)) refs.push_back({folder, f, 2});
        }
      }
    }
    std::sort(refs.begin(), refs.end(), [](const auto& a, const auto& b) {
      return std::tie(a.folder, a.frame) < std::tie(b.folder, b.frame);
    });
  }
  std::vector<EvalItem> items;
  std::map<std::pair<std::string, int>, std::shared_ptr<KittiRawDrive>> drives;
  for (const auto& ref : refs) {
    auto& d = drives[{ref.folder, ref.camera}];
    if (!d) d = std::make_shared<KittiRawDrive>(KittiRawDrive::Open(root / ref.folder, ref.camera));
    if (!d->DepthPath(ref.frame)) {
      throw IoError(root / ref.folder, 0,
                    fmt::format("frame {} has no projected depth PNG", ref.frame));
    }
    EvalItem item;
    const int f = ref.frame;
    item.image = [d, f] { return d->LoadImage(f); };
    item.depth = [d, f] { return d->LoadDepth(f); };
    item.camera = d->camera();
    items.push_back(std::move(item));
  }
  return items;
}

std::vector<EvalItem> SyntheticItems(const fs::path& root, std::vector<std::string> seqs,
                                     int every) {
  if (seqs.empty()) {
    for (const auto& e : fs::directory_iterator(root / "sequences")) {
      if (e.is_directory()) seqs.push_back(e.path().filename().string());
    }
    std::sort(seqs.begin(), seqs.end());
  }
  std::vector<EvalItem> items;
  for (const auto& id : seqs) {
    auto seq = std::make_shared<KittiOdometrySequence>(KittiOdometrySequence::Open(root, id));
    const fs::path depth_dir = seq->sequence_dir() / "depth_2";
    if (!fs::is_directory(depth_dir)) {
      throw IoError(depth_dir, 0, "no ground-truth depth (depth_2/) in this sequence");
    }
    for (size_t f = 0; f < seq->size(); f += static_cast<size_t>(every)) {
      EvalItem item;
      item.image = [seq, f] { return seq->LoadImage(f); };
      const fs::path dp = depth_dir / fmt::format("{:06d}.png", f);
      item.depth = [dp] { return ReadDepthPng(dp); };
      item.camera = seq->camera();
      items.push_back(std::move(item));
    }
  }
  return items;
}

}  // namespace

void RegisterEvalDepth(CLI::App& app) {
  struct Args {
    fs::path model, data, json;
    std::string split;
    std::vector<std::string> seqs;
    int every = 1, threads = 2;
    DepthEvalOptions eval;
    bool no_median = false, no_crop = false, constant = false;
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
  cmd->add_flag("--no-median-scaling", a->no_median, "The model is metric: no per-image scaling");
  cmd->add_flag("--no-crop", a->no_crop, "Evaluate the whole image (no Garg crop)");
  cmd->add_option("--threads", a->threads, "LibTorch threads")->capture_default_str();
  cmd->add_option("--json", a->json, "Write the errors as JSON");
  cmd->add_flag("--constant-baseline", a->constant,
                "Evaluate a constant-depth prediction instead of the model (with median scaling: "
                "each image's median ground-truth depth everywhere), the baseline to beat");
  cmd->callback([a] {
    if (a->every < 1) throw ConfigError("--every", 0, "must be at least 1");
    DepthEvalOptions options = a->eval;
    options.median_scaling = !a->no_median;
    options.garg_crop = !a->no_crop;
    const DepthPoseModel model = DepthPoseModel::Load(a->model, {a->threads});
    const bool synthetic = fs::is_directory(a->data / "sequences");
    if (!fs::is_directory(a->data)) throw IoError(a->data, 0, "dataset folder not found");
    const std::vector<EvalItem> items =
        synthetic ? SyntheticItems(a->data, a->seqs, a->every) : RawItems(a->data, a->split);
    if (items.empty()) throw IoError(a->data, 0, "no frame with ground-truth depth found");
    std::vector<DepthErrors> per_image;
    Progress progress("images", items.size());
    for (const auto& item : items) {
      const cv::Mat image = item.image();
      const cv::Mat gt = item.depth();
      if (gt.size() != image.size()) {
        throw IoError(a->data, 0, "a ground-truth depth map differs in size from its image");
      }
      if (a->constant) {
        per_image.push_back(
            ComputeDepthErrors(gt, cv::Mat(gt.size(), CV_32F, cv::Scalar(10.0)), options));
      } else {
        const DepthPrediction p = model.PredictDepth(image, item.camera);
        per_image.push_back(ComputeDepthErrors(gt, p.depth_m, options));
      }
      progress.Advance();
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
