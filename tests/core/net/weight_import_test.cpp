#include "core/net/weight_import.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "tests/support/build_paths.h"
#include "tests/support/error_matchers.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo::net {
namespace {

bool HavePythonTorch() {
  return std::system("/usr/bin/python3 -c 'import torch, torchvision' >/dev/null 2>&1") == 0;
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(WeightImport, Monodepth2FolderThroughTheConverter) {
  if (!HavePythonTorch())
    GTEST_SKIP() << "/usr/bin/python3 with torch and torchvision is absent (python3-torch, "
                    "python3-torchvision)";
  testing::TempDir dir;
  const std::string tools = std::string(testing::SourceDir()) + "/tools/";
  ASSERT_EQ(
      std::system(
          ("/usr/bin/python3 " + tools + "make_md2_fixture.py " + (dir / "md2").string()).c_str()),
      0);
  ASSERT_EQ(std::system(("/usr/bin/python3 " + tools + "convert_pth.py " + (dir / "md2").string() +
                         " " + (dir / "converted").string() + " >/dev/null")
                            .c_str()),
            0);
  DevNetConfig c;
  c.planes = 8;
  c.height = 64;
  c.width = 128;
  torch::manual_seed(1);
  DevNet model(c);
  const ImportReport report = ImportMonodepth2Weights(dir / "converted", model);
  EXPECT_EQ(report.files.size(), 4u);
  // Every encoder tensor (120 each, buffers included) maps by name.
  EXPECT_GE(report.copied.size(), 240u);
  EXPECT_TRUE(Contains(report.copied, "depth_decoder.decoder.0.conv.conv.weight"));
  EXPECT_TRUE(
      Contains(report.partial, "depth_decoder.decoder.1.conv.conv.weight"));  // + embedding inputs
  EXPECT_TRUE(Contains(report.partial, "pose_decoder.net.3.weight"));         // 12 -> 8 outputs
  EXPECT_EQ(
      std::count_if(report.skipped.begin(), report.skipped.end(),
                    [](const std::string& s) { return s.find("decoder.1") != std::string::npos; }),
      8);  // the four 1-channel disparity heads (decoder.10-13, weight and bias)
  std::ifstream in(dir / "md2/checksums.json");
  const auto sums = nlohmann::json::parse(in);
  const auto params = model->named_parameters();
  const auto buffers = model->named_buffers();
  for (const auto& [name, value] : sums.items()) {
    const torch::Tensor* t = params.find(name);
    if (t == nullptr) t = buffers.find(name);
    ASSERT_NE(t, nullptr) << name;
    EXPECT_NEAR(t->to(torch::kFloat64).sum().item<double>(), value.get<double>(),
                1e-4 * (1.0 + std::fabs(value.get<double>())))
        << name;
  }
  // The brightness rows of the pose head start at zero: a = 1, b = 0.
  EXPECT_EQ(params["pose_decoder.net.3.weight"].narrow(0, 6, 2).abs().sum().item<float>(), 0.0f);
  // The embedding input channels of an imported skip convolution are zero.
  const torch::Tensor w1 = params["depth_decoder.decoder.1.conv.conv.weight"];
  EXPECT_EQ(w1.narrow(1, 256 + 256, w1.size(1) - 512).abs().sum().item<float>(), 0.0f);
}

TEST(WeightImport, UnconvertedOrMissingFilesAreClearErrors) {
  testing::TempDir dir;
  DevNetConfig c;
  c.planes = 8;
  c.height = 64;
  c.width = 128;
  DevNet model(c);
  EXPECT_INPUT_ERROR(ImportMonodepth2Weights(dir / "absent", model), IoError, 0,
                     "weights folder not found");
  std::filesystem::create_directories(dir / "empty");
  EXPECT_INPUT_ERROR(ImportMonodepth2Weights(dir / "empty", model), IoError, 0,
                     "convert .pth files");
  dir.Write("bad/encoder.pt", "PK\x03\x04 truncated");
  EXPECT_INPUT_ERROR(ImportMonodepth2Weights(dir / "bad", model), IoError, 0, "cannot read");
}

c10::Dict<c10::IValue, c10::IValue> ReadDict(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  return torch::pickle_load(bytes).toGenericDict();
}

TEST(WeightImport, DevNetReleasedCheckpointGivesThePyTorchForward) {
  if (!HavePythonTorch())
    GTEST_SKIP() << "/usr/bin/python3 with torch and torchvision is absent (python3-torch, "
                    "python3-torchvision)";
  testing::TempDir dir;
  // A real KITTI frame where ../shared/data has it; else a frame of smooth noise.
  std::filesystem::path frame =
      testing::SharedData("kitti_odometry_06_excerpt/colour_frames/image_2/000012.png");
  if (!std::filesystem::exists(frame)) {
    cv::Mat noise(96, 320, CV_8UC3);
    cv::randu(noise, 0, 255);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3);
    frame = dir / "frame.png";
    cv::imwrite(frame.string(), noise);
  }
  const std::string tools = std::string(testing::SourceDir()) + "/tools/";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + tools + "make_released_fixture.py " +
                         (dir / "released").string() + " " + frame.string() + " >/dev/null")
                            .c_str()),
            0);
  ASSERT_EQ(
      std::system(("/usr/bin/python3 " + tools + "convert_pth.py " + (dir / "released").string() +
                   " " + (dir / "converted").string() + " >/dev/null")
                      .c_str()),
      0);
  const auto ref = ReadDict(dir / "released" / "reference.pt");
  const torch::Tensor image = ref.at("image").toTensor();
  DevNetConfig c;
  c.planes = 8;
  c.height = 64;
  c.width = 128;
  c.decoder = "released";
  auto predict = [&](ReleasedPlaneOrder order) {
    torch::manual_seed(1);
    DevNet model(c);
    const ImportReport report = ImportMonodepth2Weights(dir / "converted", model, order);
    EXPECT_TRUE(report.skipped.empty()) << report.skipped.front();
    EXPECT_TRUE(report.partial.empty());
    model->eval();
    torch::NoGradGuard no_grad;
    const Planes planes = MakePlanes(1, c.plane_options(), false);
    return model->PredictDepth(image, planes, 0.58 * 128, 1.92 * 64, 63.5, 31.5, true);
  };
  const DepthOutputs out = predict(ReleasedPlaneOrder::kFarToNear);
  // The largest difference relative to the tensor's largest magnitude (measured: densities
  // 2e-7 .. 3e-7 at the four scales, depth 6e-5).
  auto relative = [](const torch::Tensor& a, const torch::Tensor& b) {
    return ((a - b).abs().max() / b.abs().max()).item<double>();
  };
  for (int s = 0; s < 4; ++s) {
    const torch::Tensor expected = ref.at("sigma" + std::to_string(s)).toTensor();
    ASSERT_EQ(out.sigma[s].sizes(), expected.sizes()) << "scale " << s;
    EXPECT_LT(relative(out.sigma[s], expected), 1e-4) << "scale " << s;
  }
  // The depth where the ray is absorbed (weights summing to over 0.1): the normalised depth
  // divides by that sum, so the weights' float rounding reaches it 1 / sum times magnified
  // (where every density of a ray sits at ReLU's zero (+1e-8) it divides ~1e-5 by ~1e-5 and
  // moves by 1e-3; the fixture lifts the heads' biases to avoid that). Measured on an AMD EPYC:
  // 1.1e-4 over the rays absorbed past 0.01 (all of them), 4e-5 past 0.1 (94 %), 5e-6 past 0.3;
  // an import error (the planes' order below) moves it by far more than 1e-4.
  const torch::Tensor depth = ref.at("depth").toTensor();
  ASSERT_TRUE(out.render[0].weights.defined());
  const torch::Tensor absorbed = out.render[0].weights.sum(1, true) > 0.1;
  EXPECT_GT(absorbed.to(torch::kFloat32).mean().item<float>(), 0.9f);
  EXPECT_LT(relative(out.render[0].depth.masked_select(absorbed), depth.masked_select(absorbed)),
            1e-4);
  EXPECT_GT(depth.std().item<double>(), 1e-3);  // a depth map, not a constant
  // Read as near-to-far, the same weights give the planes in the other order.
  const DepthOutputs reversed = predict(ReleasedPlaneOrder::kNearToFar);
  EXPECT_LT(relative(reversed.sigma[0].flip({1}), ref.at("sigma0").toTensor()), 1e-4);
  EXPECT_GT(
      relative(reversed.render[0].depth.masked_select(absorbed), depth.masked_select(absorbed)),
      1e-2);
  // Released weights into the paper's decoder: refused, naming the file.
  DevNetConfig paper = c;
  paper.decoder = "paper";
  DevNet other(paper);
  EXPECT_INPUT_ERROR(ImportMonodepth2Weights(dir / "converted", other), IoError, 0,
                     "released decoder");
}

}  // namespace
}  // namespace devo::net
