#include "core/config/config_reader.h"

#include <gtest/gtest.h>

#include <sstream>

#include "core/config/run_config.h"
#include "core/config/train_config.h"
#include "tests/support/build_paths.h"
#include "tests/support/error_matchers.h"

namespace devo {
namespace {

TEST(ConfigReader, ReadsNestedKeysAndRejectsUnknownOnesWithTheirLine) {
  ConfigReader r =
      ConfigReader::FromText("a: 1.5\nsection:\n  n: 3\n  flag: true\n  typo: 4\n", "c.yaml");
  double a = 0;
  int n = 0;
  bool flag = false;
  r.Read("a", &a);
  r.Read("section.n", &n);
  r.Read("section.flag", &flag);
  EXPECT_EQ(a, 1.5);
  EXPECT_EQ(n, 3);
  EXPECT_TRUE(flag);
  EXPECT_INPUT_ERROR(r.Finish(), ConfigError, 5, "unknown key 'section.typo'");
}

TEST(ConfigReader, MalformedValuesNameKeyAndLine) {
  {
    ConfigReader r = ConfigReader::FromText("x: 1\ny: abc\n", "c.yaml");
    double y = 0;
    EXPECT_INPUT_ERROR(r.Read("y", &y), ConfigError, 2, "expected a number");
  }
  {
    ConfigReader r = ConfigReader::FromText("y: nan\n", "c.yaml");
    double y = 0;
    EXPECT_INPUT_ERROR(r.Read("y", &y), ConfigError, 1, "finite");
  }
  {
    ConfigReader r = ConfigReader::FromText("k: 2.5\n", "c.yaml");
    int k = 0;
    EXPECT_INPUT_ERROR(r.Read("k", &k), ConfigError, 1, "integer");
  }
  {
    ConfigReader r = ConfigReader::FromText("b: maybe\n", "c.yaml");
    bool b = false;
    EXPECT_INPUT_ERROR(r.Read("b", &b), ConfigError, 1, "true or false");
  }
  EXPECT_INPUT_ERROR(ConfigReader::FromText("a: [1, 2\n", "c.yaml"), ConfigError, 2, "YAML");
  EXPECT_INPUT_ERROR(ConfigReader::FromText("a: 1\na: 2\n", "c.yaml"), ConfigError, 2, "twice");
  EXPECT_INPUT_ERROR(ConfigReader::FromText("- 1\n- 2\n", "c.yaml"), ConfigError, 1, "map");
}

TEST(ConfigReader, AbsentKeysKeepDefaultsAndListsRead) {
  ConfigReader r = ConfigReader::FromText("seqs: [\"00\", \"01\"]\n", "c.yaml");
  std::vector<std::string> seqs;
  double untouched = 7;
  r.Read("seqs", &seqs);
  r.Read("missing", &untouched);
  EXPECT_EQ(seqs, (std::vector<std::string>{"00", "01"}));
  EXPECT_EQ(untouched, 7);
  r.Finish();
}

TEST(TrainConfigReader, KeysOverABaseKeepTheBaseWhereAbsentAndRangesNameTheKey) {
  TrainConfig base;
  base.optim.lr = 5e-5;
  base.validation.every = 25;
  base.data.replay_fraction = 0.25;
  ConfigReader r = ConfigReader::FromText("optim:\n  batch_size: 3\n", "adapt.yaml");
  const TrainConfig c = ReadTrainConfig(r, base);
  EXPECT_EQ(c.optim.batch_size, 3);
  EXPECT_EQ(c.optim.lr, 5e-5);
  EXPECT_EQ(c.validation.every, 25);
  EXPECT_EQ(c.data.replay_fraction, 0.25);
  ConfigReader bad = ConfigReader::FromText("data:\n  replay_fraction: 1.0\n", "adapt.yaml");
  EXPECT_INPUT_ERROR(ReadTrainConfig(bad), ConfigError, 2, "data.replay_fraction");
  ConfigReader kind = ConfigReader::FromText("data:\n  kind: drive\n", "adapt.yaml");
  EXPECT_INPUT_ERROR(ReadTrainConfig(kind), ConfigError, 2, "kitti_raw_drive");
  ConfigReader patience = ConfigReader::FromText("validation:\n  patience: 0\n", "adapt.yaml");
  EXPECT_INPUT_ERROR(ReadTrainConfig(patience), ConfigError, 2, "validation.patience");
  for (const char* share : {"1.0", "-0.1", ".nan"}) {
    ConfigReader blend =
        ConfigReader::FromText(std::string("init_blend: ") + share + "\n", "a.yaml");
    EXPECT_INPUT_ERROR(ReadTrainConfig(blend), ConfigError, 1, "init_blend");
    ConfigReader budget =
        ConfigReader::FromText(std::string("forgetting_budget: ") + share + "\n", "a.yaml");
    EXPECT_INPUT_ERROR(ReadTrainConfig(budget), ConfigError, 1, "forgetting_budget");
  }
}

TEST(ConfigWriter, RoundTripsTrainAndRunConfigs) {
  TrainConfig t;
  t.optim.lr = 3e-4;
  t.data.sequences = {"11", "12"};
  t.loss.occlusion_mask = false;
  t.data.replay_fraction = 0.25;
  t.data.replay_sequences = {"11"};
  t.validation.every = 25;
  t.optim.max_minutes = 12.5;
  t.init_blend = 0.3;
  t.forgetting_budget = 0.03;
  ConfigWriter w;
  WriteTrainConfig(t, &w);
  ConfigReader r = ConfigReader::FromText(w.Yaml(), "dump.yaml");
  const TrainConfig back = ReadTrainConfig(r);
  EXPECT_EQ(back.optim.lr, 3e-4);
  EXPECT_EQ(back.data.sequences, t.data.sequences);
  EXPECT_FALSE(back.loss.occlusion_mask);
  EXPECT_EQ(back.data.replay_fraction, 0.25);
  EXPECT_EQ(back.data.replay_sequences, t.data.replay_sequences);
  EXPECT_EQ(back.validation.every, 25);
  EXPECT_EQ(back.optim.max_minutes, 12.5);
  EXPECT_EQ(back.init_blend, 0.3);
  EXPECT_EQ(back.forgetting_budget, 0.03);

  RunConfig c;
  c.window = 7;
  c.refine_options.huber = 5.5;
  ConfigWriter w2;
  WriteRunConfig(c, &w2);
  ConfigReader r2 = ConfigReader::FromText(w2.Yaml(), "run.yaml");
  const RunConfig back2 = ReadRunConfig(r2);
  EXPECT_EQ(back2.window, 7);
  EXPECT_EQ(back2.refine_options.huber, 5.5);
  for (const bool marginalize : {false, true}) {
    RunConfig m;
    m.refine_options.marginalize = marginalize;
    m.refine_options.photometric_sigma = 1.5;
    m.tracking.search_deg = 2;
    m.keyframe.flow_t = 0.03;
    ConfigWriter w3;
    WriteRunConfig(m, &w3);
    ConfigReader r3 = ConfigReader::FromText(w3.Yaml(), "run.yaml");
    const RunConfig back3 = ReadRunConfig(r3);
    EXPECT_EQ(back3.refine_options.marginalize, marginalize);
    EXPECT_EQ(back3.refine_options.photometric_sigma, 1.5);
    EXPECT_EQ(back3.tracking.search_deg, 2.0);
    EXPECT_EQ(back3.keyframe.flow_t, 0.03);
  }
}

TEST(RunConfig, RangeChecksNameTheKey) {
  ConfigReader r = ConfigReader::FromText("window: 1\n", "run.yaml");
  EXPECT_INPUT_ERROR(ReadRunConfig(r), ConfigError, 1, "'window'");
  ConfigReader r2 = ConfigReader::FromText("refine:\n  huber: -1\n", "run.yaml");
  EXPECT_INPUT_ERROR(ReadRunConfig(r2), ConfigError, 2, "refine.huber");
  ConfigReader r3 = ConfigReader::FromText("tracking:\n  search_deg: 30\n", "run.yaml");
  EXPECT_INPUT_ERROR(ReadRunConfig(r3), ConfigError, 2, "tracking.search_deg");
  ConfigReader r4 = ConfigReader::FromText("refine:\n  photometric_sigma: -2\n", "run.yaml");
  EXPECT_INPUT_ERROR(ReadRunConfig(r4), ConfigError, 2, "refine.photometric_sigma");
  ConfigReader r5 = ConfigReader::FromText("work_width: 320\nthreads: -1\n", "run.yaml");
  EXPECT_INPUT_ERROR(ReadRunConfig(r5), ConfigError, 2, "'threads'");
}

TEST(RunConfig, AutomaticInferenceThreadsFollowTheOverlap) {
  ConfigReader r = ConfigReader::FromText("window: 5\n", "run.yaml");
  RunConfig c = ReadRunConfig(r);
  EXPECT_EQ(c.threads, 0);
  EXPECT_TRUE(c.overlap);
  EXPECT_EQ(InferenceThreads(c), 1);  // DevNet beside the one-thread solver
  c.overlap = false;
  EXPECT_EQ(InferenceThreads(c), 2);
  c.overlap = true;
  c.refine = false;
  EXPECT_EQ(InferenceThreads(c), 2);  // no refinement to overlap
  c.threads = 3;
  EXPECT_EQ(InferenceThreads(c), 3);  // an explicit count is kept
  ConfigReader r2 = ConfigReader::FromText("refine:\n  overlap: false\n", "run.yaml");
  const RunConfig off = ReadRunConfig(r2);
  EXPECT_FALSE(off.overlap);
  ConfigWriter w;
  WriteRunConfig(off, &w);
  ConfigReader r3 = ConfigReader::FromText(w.Yaml(), "dump.yaml");
  EXPECT_FALSE(ReadRunConfig(r3).overlap);
}

}  // namespace
}  // namespace devo

namespace devo {
namespace {

TEST(ShippedConfigs, EveryConfigUnderConfigsLoads) {
  const std::filesystem::path dir = std::filesystem::path(testing::SourceDir()) / "configs";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    ConfigReader r = ConfigReader::FromFile(e.path());
    const std::string name = e.path().filename().string();
    if (name.rfind("train", 0) == 0 || name.rfind("adapt", 0) == 0) {
      EXPECT_NO_THROW(ReadTrainConfig(r)) << e.path();
    } else {
      EXPECT_NO_THROW(ReadRunConfig(r)) << e.path();
    }
    ++n;
  }
  EXPECT_GE(n, 4);
}

// The dotted keys of a YAML text as ConfigWriter writes it (two spaces a level).
std::vector<std::string> DottedKeys(const std::string& yaml) {
  std::vector<std::string> keys, stack;
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line)) {
    const size_t indent = line.find_first_not_of(' ');
    const size_t colon = line.find(':');
    if (indent == std::string::npos || colon == std::string::npos || line[indent] == '#') continue;
    stack.resize(indent / 2);
    const std::string key = line.substr(indent, colon - indent);
    const bool leaf = line.find_first_not_of(' ', colon + 1) != std::string::npos &&
                      line[line.find_first_not_of(' ', colon + 1)] != '#';
    if (leaf) {
      std::string dotted;
      for (const auto& s : stack) dotted += s + ".";
      keys.push_back(dotted + key);
    } else {
      stack.push_back(key);
    }
  }
  return keys;
}

TEST(ShippedConfigs, DefaultYamlListsEveryKeyWithTheCompiledDefault) {
  const auto path = std::filesystem::path(testing::SourceDir()) / "configs" / "default.yaml";
  ConfigReader file = ConfigReader::FromFile(path);
  const RunConfig from_file = ReadRunConfig(file);  // unknown keys would throw here
  ConfigWriter a, b;
  WriteRunConfig(from_file, &a);
  WriteRunConfig(RunConfig{}, &b);
  EXPECT_EQ(a.Yaml(), b.Yaml()) << "configs/default.yaml and run_config.h disagree";
  const std::vector<std::string> keys = DottedKeys(b.Yaml());
  EXPECT_GT(keys.size(), 40u);
  for (const auto& k : keys) EXPECT_TRUE(file.Has(k)) << k << " is not in configs/default.yaml";
}

}  // namespace
}  // namespace devo
