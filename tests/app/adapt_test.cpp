// `devo adapt` as a user meets it: the adapted model fits the sequence's own objective better,
// keeps the original model's metric scale, records how it was made, and the original model is
// left as it was; bad input is one line and exit code 2.
#include <gtest/gtest.h>

#include <cmath>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/support/devo_cli.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {
namespace fs = std::filesystem;
using Result = testing::DevoResult;
Result Devo(const std::string& args) { return testing::RunDevo(args); }

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json Json(const fs::path& p) { return nlohmann::json::parse(Slurp(p)); }

TEST(Adapt, FitsTheSequenceKeepsTheMetricScaleAndLeavesTheModelAlone) {
  testing::TempDir dir;
  const std::string data = (dir / "data").string();
  ASSERT_EQ(Devo("synth --out " + data +
                 " --frames 12 --seed 33 --width 192 --height 64 "
                 "--supersample 1 --look overcast")
                .code,
            0);
  const fs::path model = dir / "model";
  ASSERT_EQ(Devo("init-model --out " + model.string() +
                 " --height 64 --width 192 --planes 8 "
                 "--seed 2")
                .code,
            0);
  ASSERT_EQ(Devo("calibrate --model " + model.string() + " --data " + data + " --every 3").code, 0);
  const std::string weights = Slurp(model / "model.pt"), meta = Slurp(model / "meta.json");
  std::ofstream(dir / "adapt.yaml") << "optim:\n  batch_size: 2\n  prefetch: 1\n"
                                       "validation:\n  every: 2\n  samples: 4\n";
  const fs::path out = dir / "adapted";
  const std::string common = "adapt --sequence " + data + "/sequences/00 --model " +
                             model.string() + " --config " + (dir / "adapt.yaml").string();
  const Result r = Devo(common + " --steps 6 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("model: " + out.string()), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(model / "model.pt"), weights);
  EXPECT_EQ(Slurp(model / "meta.json"), meta);

  const auto record = Json(out / "adapt.json");
  EXPECT_EQ(record.at("steps").get<int64_t>(), 6);
  EXPECT_EQ(record.at("from_model").get<std::string>(), model.string());
  EXPECT_GT(record.at("loss_before").get<double>(), 0.0);
  EXPECT_LT(record.at("loss_best_adapted").get<double>(), record.at("loss_before").get<double>());
  // The output is a blend of the original and the adapted weights, its objective evaluated
  // again (not the adapted model's): the default share 0.3, or as much more (steps of 0.1, at
  // most 0.9) as the forgetting check needed, whose record says why.
  const auto& forgetting = record.at("forgetting");
  EXPECT_EQ(forgetting.at("budget").get<double>(), 0.03);
  const double bound = forgetting.at("bound").get<double>();
  EXPECT_NEAR(bound, 1.03 * forgetting.at("original_abs_rel").get<double>(), 1e-12);
  EXPECT_GT(forgetting.at("original_abs_rel").get<double>(), 0.0);
  const auto& tried = forgetting.at("tried");
  ASSERT_FALSE(tried.empty());
  EXPECT_EQ(tried.front().at("init_blend").get<double>(), 0.3);
  for (size_t i = 0; i + 1 < tried.size(); ++i) {
    EXPECT_GT(tried[i].at("abs_rel").get<double>(), bound) << i;  // failed, so raised
    EXPECT_NEAR(tried[i + 1].at("init_blend").get<double>(),
                tried[i].at("init_blend").get<double>() + 0.1, 1e-9);
  }
  const double share = tried.back().at("init_blend").get<double>();
  EXPECT_TRUE(tried.back().at("abs_rel").get<double>() <= bound || share > 0.9 - 1e-9);
  EXPECT_EQ(record.at("init_blend").get<double>(), share);
  EXPECT_TRUE(std::isfinite(record.at("loss_after").get<double>()));
  EXPECT_NE(record.at("loss_after").get<double>(), record.at("loss_best_adapted").get<double>());
  EXPECT_EQ(record.at("replay").at("fraction").get<double>(), 0.25);
  EXPECT_NE(record.at("protocol").get<std::string>().find("reported apart"), std::string::npos);
  const auto adapted_meta = Json(out / "meta.json");
  EXPECT_NE(adapted_meta.at("scale_source").get<std::string>().find("devo adapt"),
            std::string::npos);
  EXPECT_EQ(adapted_meta.at("metres_per_unit").get<double>(),
            record.at("scale").at("metres_per_unit").get<double>());
  // The training folder keeps the log, not the weights.
  EXPECT_TRUE(fs::exists(dir / "adapted.adapt" / "train_log.jsonl"));
  EXPECT_FALSE(fs::exists(dir / "adapted.adapt" / "checkpoints"));

  // The anchor, checked through eval-depth against the exact depth: the adapted model's own
  // metric depth has the original's ratio to the truth.
  const auto ratio = [&](const fs::path& m) {
    const fs::path json = dir / (m.filename().string() + "_depth.json");
    const Result e = Devo("eval-depth --model " + m.string() + " --data " + data +
                          " --every 3 --no-median-scaling --json " + json.string());
    EXPECT_EQ(e.code, 0) << e.output;
    return Json(json).at("median_scale_mean").get<double>();
  };
  EXPECT_NEAR(ratio(out) / ratio(model), 1.0, 0.1);

  // Bad input: one line naming what is wrong, exit code 2, nothing written.
  const Result again = Devo(common + " --steps 2 --out " + out.string());
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.output.find("exists already"), std::string::npos) << again.output;
  const Result root = Devo("adapt --sequence " + data + " --model " + model.string() + " --out " +
                           (dir / "x").string());
  EXPECT_EQ(root.code, 2);
  EXPECT_NE(root.output.find("--seq"), std::string::npos) << root.output;
  std::ofstream(dir / "typo.yaml") << "optim:\n  batch_sise: 2\n";
  const Result typo =
      Devo("adapt --sequence " + data + "/sequences/00 --model " + model.string() + " --config " +
           (dir / "typo.yaml").string() + " --out " + (dir / "y").string());
  EXPECT_EQ(typo.code, 2);
  EXPECT_NE(typo.output.find("typo.yaml:2"), std::string::npos) << typo.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_FALSE(fs::exists(dir / "y"));
}

}  // namespace
}  // namespace devo
