#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "app/commands.h"
#include "core/common/error.h"
#include "core/io/image_io.h"
#include "core/net/depth_pose_model.h"
#include "core/odometry/camera_height_scale.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

// Inverse depth in a perceptual colour map (near bright), as depth papers show it.
cv::Mat ColourDepth(const cv::Mat& depth_m, double max_depth_m) {
  cv::Mat inv;
  cv::divide(1.0, cv::max(depth_m, 1e-3), inv, CV_32F);
  double lo = 0, hi = 0;
  cv::minMaxLoc(inv, &lo, &hi);
  lo = std::max(lo, 1.0 / max_depth_m);
  cv::Mat u8;
  inv.convertTo(u8, CV_8U, 255.0 / std::max(hi - lo, 1e-9), -255.0 * lo / std::max(hi - lo, 1e-9));
  cv::Mat colour;
  cv::applyColorMap(u8, colour, cv::COLORMAP_MAGMA);
  return colour;
}

cv::Mat ColourUncertainty(const cv::Mat& sigma_m, const cv::Mat& depth_m) {
  cv::Mat rel;
  cv::divide(sigma_m, cv::max(depth_m, 1e-3), rel, 1.0, CV_32F);  // relative: sigma / depth
  cv::Mat u8;
  rel.convertTo(u8, CV_8U, 255.0);  // 0 .. 100 %
  cv::Mat colour;
  cv::applyColorMap(u8, colour, cv::COLORMAP_VIRIDIS);
  return colour;
}

}  // namespace

void RegisterDepth(CLI::App& app) {
  auto model_dir = std::make_shared<fs::path>();
  auto images = std::make_shared<std::vector<fs::path>>();
  auto out = std::make_shared<fs::path>();
  auto threads = std::make_shared<int>(2);
  auto fx = std::make_shared<double>(0.0);
  auto camera_height = std::make_shared<double>(0.0);
  CLI::App* cmd = app.add_subcommand(
      "depth", "Single-image DevNet depth: KITTI depth PNG, colour map, uncertainty");
  cmd->add_option("--model", *model_dir, "Model folder (meta.json, model.pt)")->required();
  cmd->add_option("--image", *images, "Input image(s), any size")->required();
  cmd->add_option("--out", *out, "Output folder")->required();
  cmd->add_option("--threads", *threads, "LibTorch threads")->capture_default_str();
  cmd->add_option("--fx", *fx,
                  "Focal length (px) of the input images; default: the model's training intrinsics "
                  "scaled to the image, principal point at the centre");
  cmd->add_option("--camera-height", *camera_height,
                  "Scale each image by the camera's height above the road (m, KITTI 1.65): the "
                  "road plane fitted to its lower-image depth, the camera taken as level; an image "
                  "without one is an error");
  cmd->callback([=] {
    if (*camera_height < 0) throw ConfigError("--camera-height", 0, "must be positive");
    const DepthPoseModel model = DepthPoseModel::Load(*model_dir, {*threads});
    for (const fs::path& path : *images) {
      const cv::Mat image = ReadColourImage(path);
      PinholeCamera cam = model.DefaultCamera(image.cols, image.rows);
      if (*fx > 0.0) {
        cam.fx = cam.fy = *fx;
        cam.cx = 0.5 * image.cols - 0.5;
        cam.cy = 0.5 * image.rows - 0.5;
      }
      DepthPrediction p = model.PredictDepth(image, cam);
      std::string scale =
          model.spec().metres_per_unit > 0
              ? fmt::format("metres: the model's scale, {:.4g} m a unit", model.metres_per_unit())
              : std::string("network units: the model has no metric scale");
      if (*camera_height > 0) {
        const GroundPlane plane = FitGroundPlaneToDepth(p.depth_m, p.uncertainty_m, cam);
        if (!plane.found) {
          throw IoError(path, 0,
                        fmt::format("--camera-height: no road plane found ({}); the depth "
                                    "cannot be scaled by it",
                                    plane.reason));
        }
        const double k = *camera_height / plane.height;
        p.depth_m *= k;
        p.uncertainty_m *= k;
        scale = fmt::format("metres: camera height {} m over a road plane of {} points (x{:.4f})",
                            *camera_height, plane.inliers, k);
      }
      const std::string stem = path.stem().string();
      WriteDepthPng(*out / (stem + "_depth.png"), p.depth_m);
      WriteImage(*out / (stem + "_depth_colour.png"),
                 ColourDepth(p.depth_m, model.spec().max_depth_m));
      WriteImage(*out / (stem + "_uncertainty.png"), ColourUncertainty(p.uncertainty_m, p.depth_m));
      double lo = 0, hi = 0;
      cv::minMaxLoc(p.depth_m, &lo, &hi);
      std::printf("%s: %dx%d, depth %.2f..%.2f (%s) -> %s\n", path.c_str(), image.cols, image.rows,
                  lo, hi, scale.c_str(), (*out / (stem + "_depth.png")).c_str());
    }
  });
}

void RegisterInitModel(CLI::App& app) {
  auto spec = std::make_shared<ModelSpec>();
  auto out = std::make_shared<fs::path>();
  auto seed = std::make_shared<uint64_t>(1);
  CLI::App* cmd =
      app.add_subcommand("init-model", "Write an untrained, seeded DevNet model folder");
  cmd->add_option("--out", *out, "Model folder to write")->required();
  cmd->add_option("--layers", spec->depth_layers, "Depth encoder: ResNet-18 or -50")
      ->check(CLI::IsMember({18, 50}))
      ->capture_default_str();
  cmd->add_option("--planes", spec->planes, "K, the number of density planes")
      ->capture_default_str();
  cmd->add_option("--height", spec->height, "Network input height (multiple of 32)")
      ->capture_default_str();
  cmd->add_option("--width", spec->width, "Network input width (multiple of 32)")
      ->capture_default_str();
  cmd->add_option("--decoder", spec->decoder,
                  "paper (Monodepth2-based, default) or released (the authors' code)")
      ->check(CLI::IsMember({"paper", "released"}))
      ->capture_default_str();
  cmd->add_option("--seed", *seed, "Initialisation seed")->capture_default_str();
  cmd->callback([=] {
    DepthPoseModel::CreateUntrained(*out, *spec, *seed);
    std::printf("init-model: wrote %s (ResNet-%d, K = %d, %dx%d, untrained)\n", out->c_str(),
                spec->depth_layers, spec->planes, spec->width, spec->height);
  });
}

void RegisterImportWeights(CLI::App& app) {
  auto spec = std::make_shared<ModelSpec>();
  auto from = std::make_shared<fs::path>();
  auto out = std::make_shared<fs::path>();
  auto plane_order = std::make_shared<std::string>("far-to-near");
  CLI::App* cmd = app.add_subcommand(
      "import-weights",
      "Make a model folder from Monodepth2-style or DevNet's released PyTorch weights (run "
      "tools/convert_pth.py on the .pth files first)");
  cmd->add_option("--from", *from, "Folder of converted encoder/depth/pose_encoder/pose .pt files")
      ->required();
  cmd->add_option("--out", *out, "Model folder to write")->required();
  cmd->add_option("--layers", spec->depth_layers, "Depth encoder of the weights: 18 or 50")
      ->check(CLI::IsMember({18, 50}))
      ->capture_default_str();
  cmd->add_option("--planes", spec->planes, "K of the new density heads")->capture_default_str();
  cmd->add_option("--height", spec->height, "Network input height")->capture_default_str();
  cmd->add_option("--width", spec->width, "Network input width")->capture_default_str();
  cmd->add_option("--decoder", spec->decoder,
                  "paper (Monodepth2 weights: its decoder convolutions, new density heads) or "
                  "released (DevNet's released checkpoint: its whole attention decoder)")
      ->check(CLI::IsMember({"paper", "released"}))
      ->capture_default_str();
  cmd->add_option("--released-plane-order", *plane_order,
                  "Density channel 0 of released weights is the far plane (the released code) "
                  "or the near one (devo)")
      ->check(CLI::IsMember({"far-to-near", "near-to-far"}))
      ->capture_default_str();
  cmd->callback([=] {
    const auto summary =
        DepthPoseModel::ImportMonodepth2(*from, *out, *spec, 1, *plane_order == "near-to-far");
    std::printf(
        "import-weights: %d tensors copied, %d copied into the leading part (rest zeroed), %zu "
        "skipped -> %s\n",
        summary.copied, summary.partial, summary.skipped.size(), out->c_str());
    for (const auto& s : summary.skipped) std::printf("  skipped %s\n", s.c_str());
  });
}

}  // namespace devo::app
