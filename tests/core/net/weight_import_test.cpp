#include "core/net/weight_import.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/error.h"
#include "tests/support/error_matchers.h"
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
  const std::string tools = std::string(DEVO_SOURCE_DIR) + "/tools/";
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

}  // namespace
}  // namespace devo::net
