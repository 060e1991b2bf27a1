// Fine-tuning machinery of `devo train` / `devo adapt`: replay mixing, one-drive datasets, the
// fixed validation objective and early stopping (patience, time limit, exact resume).
#include "core/train/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/net/batch_norm.h"
#include "core/net/checkpoint.h"
#include "core/synth/synthetic_sequence.h"
#include "core/train/batch_loader.h"
#include "core/train/objective.h"
#include "core/train/trainer.h"
#include "core/train/triplet_dataset.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo::train {
namespace {
namespace fs = std::filesystem;

// Samples that say where they come from (no images).
class Labelled final : public TripletDataset {
 public:
  Labelled(std::string name, size_t n) : name_(std::move(name)), n_(n) {}
  size_t size() const override { return n_; }
  Triplet Load(size_t index) const override {
    Triplet t;
    t.id = name_ + std::to_string(index);
    return t;
  }
  std::string Describe() const override { return name_; }

 private:
  std::string name_;
  size_t n_;
};

TEST(MixTriplets, ReplayIsTheAskedShareAndRotatesThroughTheWholeReplaySet) {
  const Labelled target("t", 30), replay("r", 100);
  const auto mixed = MixTriplets(target, replay, 0.25);
  ASSERT_EQ(mixed->size(), 40u);  // 30 + 30 * 0.25 / 0.75
  for (size_t i = 0; i < 30; ++i) {
    EXPECT_EQ(mixed->Load(i).id, "t" + std::to_string(i));
    EXPECT_EQ(mixed->LoadInEpoch(i, 7).id, "t" + std::to_string(i));  // the target stays
  }
  EXPECT_FALSE(mixed->Load(29).replay);
  EXPECT_TRUE(mixed->Load(30).replay);
  EXPECT_EQ(mixed->Load(35).id, mixed->LoadInEpoch(35, 0).id);
  EXPECT_THROW(mixed->Load(40), std::out_of_range);
  // Ten replay samples an epoch, all distinct, another ten the next epoch: the 100 replay
  // samples are all used once in ten epochs, each exactly once, then the cycle repeats.
  std::map<std::string, int> uses;
  for (int64_t epoch = 0; epoch < 10; ++epoch) {
    std::set<std::string> in_epoch;
    for (size_t i = 30; i < 40; ++i) {
      const Triplet t = mixed->LoadInEpoch(i, epoch);
      EXPECT_TRUE(t.replay);
      in_epoch.insert(t.id);
      ++uses[t.id];
    }
    EXPECT_EQ(in_epoch.size(), 10u) << "epoch " << epoch;
  }
  EXPECT_EQ(uses.size(), 100u);
  for (const auto& [id, n] : uses) EXPECT_EQ(n, 1) << id;
  for (size_t i = 30; i < 40; ++i) EXPECT_EQ(mixed->LoadInEpoch(i, 10).id, mixed->Load(i).id);
  // Not the replay set in order: neighbouring frames (nearly alike) are spread over epochs.
  std::set<std::string> first_epoch;
  for (size_t i = 30; i < 40; ++i) first_epoch.insert(mixed->Load(i).id);
  EXPECT_NE(first_epoch,
            (std::set<std::string>{"r0", "r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9"}));
  // A tiny target still gets one replay sample, a different one each epoch; fractions
  // outside (0, 1) are refused.
  const Labelled two("t", 2);
  const auto tiny = MixTriplets(two, replay, 0.1);
  ASSERT_EQ(tiny->size(), 3u);
  std::set<std::string> tiny_replayed;
  for (int64_t epoch = 0; epoch < 100; ++epoch)
    tiny_replayed.insert(tiny->LoadInEpoch(2, epoch).id);
  EXPECT_EQ(tiny_replayed.size(), 100u);
  EXPECT_THROW(MixTriplets(target, replay, 1.0), std::invalid_argument);
  EXPECT_THROW(MixTriplets(target, replay, 0.0), std::invalid_argument);
}

TEST(DriveTriplets, EveryFrameOfOneRawDriveWithBothNeighbours) {
  DEVO_REQUIRE_SHARED("kitti_raw_tiny");
  TrainDataOptions o;
  o.kind = "kitti_raw_drive";
  o.root = testing::SharedData("kitti_raw_tiny/2011_09_26/2011_09_26_drive_0023_sync").string();
  const auto d = OpenTriplets(o);
  ASSERT_EQ(d->size(), 5u);  // frames 0-6: targets 1..5
  const Triplet t = d->Load(0);
  EXPECT_NE(t.id.find("frame 1"), std::string::npos) << t.id;
  EXPECT_EQ(t.bgr[0].cols, t.camera.width);
  EXPECT_EQ(t.bgr[0].rows, t.camera.height);
  EXPECT_FALSE(t.bgr[1].empty());
  o.frame_step = 3;  // only frame 3 has neighbours 0 and 6
  EXPECT_EQ(OpenTriplets(o)->size(), 1u);
  o.frame_step = 4;
  EXPECT_THROW(OpenTriplets(o), ConfigError);
}

class EarlyStopping : public ::testing::Test {
 protected:
  void SetUp() override {
    SynthOptions o;
    o.frames = 8;
    o.seed = 2;
    o.width = 96;
    o.height = 64;
    o.supersample = 1;
    WriteKittiSequence(SyntheticSequence(o), dir_ / "data");
    config_.data.root = (dir_ / "data" / "sequences" / "00").string();  // one sequence folder
    config_.model.height = 64;
    config_.model.width = 96;
    config_.model.planes = 8;
    config_.model.min_depth_m = 1.0;
    config_.model.softplus_density = true;
    config_.optim.batch_size = 2;
    config_.optim.max_steps = 6;
    config_.optim.checkpoint_every = 100;
    config_.optim.prefetch = 1;
    config_.validation.every = 2;
    config_.validation.samples = 3;
    quiet_.show_progress = false;
  }
  static std::vector<double> Validations(const fs::path& log) {
    std::vector<double> out;
    for (const auto& line : ReadTextLines(log)) {
      if (line.text.empty()) continue;
      const auto j = nlohmann::json::parse(line.text);
      if (j.contains("validation")) out.push_back(j.at("validation").get<double>());
    }
    return out;
  }
  // An untrained model of config_.model, saved as dir_/init: a fine-tuning test's start.
  net::DevNet SaveInitialModel(uint64_t seed) {
    torch::manual_seed(seed);
    net::DevNet init(net::ConfigFromSpec(config_.model));
    init->eval();
    net::SaveModel(dir_ / "init", init, config_.model);
    return init;
  }
  testing::TempDir dir_;
  TrainConfig config_;
  TrainHooks quiet_;
};

TEST_F(EarlyStopping, ValidationLossIsRepeatableAndLeavesTheModeAlone) {
  const auto dataset = OpenTriplets(config_.data);
  ASSERT_EQ(dataset->size(), 6u);
  net::DevNetConfig nc = net::ConfigFromSpec(config_.model);
  torch::manual_seed(3);
  net::DevNet model(nc);
  const ValidationSet set(*dataset, config_.validation, 64, 96, 2, nc, 7);
  EXPECT_EQ(set.samples(), 3u);
  model->train();
  const double a = set.Loss(model, config_.loss);
  EXPECT_TRUE(model->is_training());
  const double b = set.Loss(model, config_.loss);
  EXPECT_EQ(a, b);
  EXPECT_GT(a, 0.0);
  // Frozen BatchNorms (fine-tuning) stay frozen after an evaluation.
  const int frozen = net::FreezeStatistics(*model);
  ASSERT_GT(frozen, 0);
  EXPECT_EQ(set.Loss(model, config_.loss), a);  // eval-mode BatchNorm either way
  int still_frozen = 0;
  for (const auto& m : model->modules()) {
    if (dynamic_cast<net::BatchNorm2dImpl*>(m.get()) != nullptr && !m->is_training()) {
      ++still_frozen;
    }
  }
  EXPECT_EQ(still_frozen, frozen);
  EXPECT_TRUE(model->depth_decoder->is_training());
  // Other weights, another value.
  torch::manual_seed(4);
  net::DevNet other(nc);
  EXPECT_NE(set.Loss(other, config_.loss), a);
}

TEST_F(EarlyStopping, TheFinalModelIsTheBestEvaluatedAndTheLogHasEveryEvaluation) {
  config_.optim.lr = 1e-3;
  const TrainSummary s = RunTraining(config_, dir_ / "out", false, quiet_);
  EXPECT_EQ(s.steps, 6);
  EXPECT_EQ(s.stop_reason, "steps");
  const std::vector<double> v = Validations(dir_ / "out" / "train_log.jsonl");
  ASSERT_EQ(v.size(), 3u);  // after steps 2, 4, 6 (step 0's is the summary's "before")
  double best = s.validation_before;
  int64_t best_step = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] < best) best = v[i], best_step = 2 * static_cast<int64_t>(i + 1);
  }
  EXPECT_EQ(s.validation_best, best);
  EXPECT_EQ(s.best_step, best_step);
  EXPECT_LT(s.validation_best, s.validation_before) << "six steps of Adam should fit better";
  // model/ holds the weights of the best step: they score the best value again.
  ModelSpec spec;
  net::DevNet final_model = net::LoadModel(dir_ / "out" / "model", &spec);
  EXPECT_EQ(spec.step, best_step);
  const auto dataset = OpenTriplets(config_.data);
  const ValidationSet set(*dataset, config_.validation, 64, 96, 2,
                          net::ConfigFromSpec(config_.model), config_.optim.seed ^ 0x5EEDULL);
  EXPECT_NEAR(set.Loss(final_model, config_.loss), best, 1e-6 * best);
  const auto summary = nlohmann::json::parse(ReadTextFile(dir_ / "out" / "summary.json"));
  EXPECT_EQ(summary.at("validation").at("best_step").get<int64_t>(), best_step);
}

TEST_F(EarlyStopping, PatienceEndsATrainingThatNoLongerImproves) {
  config_.optim.lr = 1e-12;  // the weights barely move: no evaluation improves by 50 %
  config_.optim.max_steps = 40;
  config_.validation.every = 1;
  config_.validation.patience = 3;
  config_.validation.min_improvement = 0.5;
  const TrainSummary s = RunTraining(config_, dir_ / "out", false, quiet_);
  EXPECT_EQ(s.stop_reason, "plateau");
  EXPECT_EQ(s.steps, 3);
  EXPECT_FALSE(s.stopped);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "model" / "model.pt"));
  EXPECT_EQ(Validations(dir_ / "out" / "train_log.jsonl").size(), 3u);
}

TEST_F(EarlyStopping, TheTimeLimitEndsTrainingWithAModel) {
  config_.optim.max_steps = 1000;
  config_.optim.max_minutes = 1e-9;
  const TrainSummary s = RunTraining(config_, dir_ / "out", false, quiet_);
  EXPECT_EQ(s.stop_reason, "time");
  EXPECT_EQ(s.steps, 1);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "model" / "model.pt"));
  // Evaluated where it stopped.
  EXPECT_EQ(Validations(dir_ / "out" / "train_log.jsonl").size(), 1u);
}

// init_blend (WiSE-FT): the final model is the share's mix of the initial model and the
// trained one (the last checkpoint, here), parameters and BatchNorm statistics alike, while
// BatchNorm's step counts stay the trained model's; without init_model it is refused.
TEST_F(EarlyStopping, InitBlendMixesTheInitialAndTheTrainedWeights) {
  net::DevNet init = SaveInitialModel(7);
  config_.validation.every = 0;  // the last model, which the last checkpoint holds too
  config_.optim.max_steps = 1;
  config_.optim.checkpoint_every = 1;
  config_.optim.lr = 1e-2;
  config_.init_blend = 0.25;
  EXPECT_THROW(RunTraining(config_, dir_ / "refused", false, quiet_), ConfigError);
  config_.init_model = (dir_ / "init").string();
  RunTraining(config_, dir_ / "out", false, quiet_);
  net::DevNet trained = net::LoadModel(dir_ / "out" / "checkpoints" / "step_00000001");
  net::DevNet blended = net::LoadModel(dir_ / "out" / "model");
  auto check = [](const torch::OrderedDict<std::string, torch::Tensor>& b,
                  const torch::OrderedDict<std::string, torch::Tensor>& t,
                  const torch::OrderedDict<std::string, torch::Tensor>& i) {
    int differ = 0;
    for (const auto& e : b) {
      const torch::Tensor& tv = t[e.key()];
      const torch::Tensor& iv = i[e.key()];
      if (!e.value().is_floating_point()) {
        EXPECT_TRUE(torch::equal(e.value(), tv)) << e.key();
        continue;
      }
      const torch::Tensor expected = 0.25 * iv + 0.75 * tv;
      EXPECT_TRUE(torch::allclose(e.value(), expected, 1e-5, 1e-6)) << e.key();
      if (!torch::equal(iv, tv)) ++differ;
    }
    return differ;
  };
  // The training moved most tensors: the mix is not the trivial one of equal models.
  EXPECT_GT(
      check(blended->named_parameters(), trained->named_parameters(), init->named_parameters()),
      static_cast<int>(init->named_parameters().size()) / 2);
  EXPECT_GT(check(blended->named_buffers(), trained->named_buffers(), init->named_buffers()), 0);
  const auto summary = nlohmann::json::parse(ReadTextFile(dir_ / "out" / "summary.json"));
  EXPECT_DOUBLE_EQ(summary.at("init_blend").get<double>(), 0.25);
}

// forgetting_budget: the share of the initial weights rises from init_blend by 0.1 until the
// forgetting check's error is within the budget over the initial model's. The check here is
// exact: 1 + |w - w_init| / |w_trained - w_init| over the parameters, which is 2 - share for
// a blend, so with a bound of 1.45 the shares 0.3, 0.4, 0.5 (1.7, 1.6, 1.5) fail and 0.6
// (1.4) is the one written; a bound never met ends at 0.9.
TEST_F(EarlyStopping, TheForgettingGuardRaisesTheShareUntilTheCheckIsWithinBudget) {
  SaveInitialModel(7);
  config_.validation.every = 0;
  config_.optim.max_steps = 1;
  config_.optim.checkpoint_every = 1;
  config_.optim.lr = 1e-2;
  config_.init_blend = 0.3;
  config_.forgetting_budget = 0.45;
  config_.init_model = (dir_ / "init").string();
  // Without a check it is refused (before any training).
  EXPECT_THROW(RunTraining(config_, dir_ / "no_check", false, quiet_), ConfigError);
  EXPECT_FALSE(fs::exists(dir_ / "no_check" / "checkpoints"));
  const auto flat = [](const fs::path& dir) {
    std::vector<torch::Tensor> all;
    for (const auto& p : net::LoadModel(dir)->parameters()) all.push_back(p.detach().flatten());
    return torch::cat(all).to(torch::kDouble);
  };
  const torch::Tensor w_init = flat(dir_ / "init");
  const auto run = [&](const std::string& name, double budget) {
    config_.forgetting_budget = budget;
    TrainHooks hooks = quiet_;
    std::vector<fs::path> asked;
    torch::Tensor w_trained;  // read once training is over, at the first question
    hooks.forgetting_error = [&](const fs::path& dir) {
      asked.push_back(dir);
      if (!w_trained.defined()) w_trained = flat(dir_ / name / "checkpoints" / "step_00000001");
      return 1 + (flat(dir) - w_init).norm().item<double>() /
                     (w_trained - w_init).norm().item<double>();
    };
    TrainSummary s = RunTraining(config_, dir_ / name, false, hooks);
    EXPECT_EQ(asked.front(), dir_ / "init");  // the initial model's error first: 1
    EXPECT_EQ(asked.size(), s.forgetting.size() + 1);
    return s;
  };
  const TrainSummary s = run("out", 0.45);
  ASSERT_EQ(s.forgetting.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.forgetting[i].first, 0.3 + 0.1 * static_cast<double>(i), 1e-9);
    EXPECT_NEAR(s.forgetting[i].second, 1.7 - 0.1 * static_cast<double>(i), 1e-4);
  }
  EXPECT_NEAR(s.forgetting_initial, 1.0, 1e-9);
  EXPECT_NEAR(s.init_blend, 0.6, 1e-9);
  const torch::Tensor w_trained = flat(dir_ / "out" / "checkpoints" / "step_00000001");
  EXPECT_TRUE(
      torch::allclose(flat(dir_ / "out" / "model"), 0.6 * w_init + 0.4 * w_trained, 1e-5, 1e-6));
  const auto summary = nlohmann::json::parse(ReadTextFile(dir_ / "out" / "summary.json"));
  EXPECT_NEAR(summary.at("init_blend").get<double>(), 0.6, 1e-9);
  EXPECT_EQ(summary.at("forgetting").at("tried").size(), 4u);
  // A bound that no blend meets (1.05; 0.9 gives 1.1) ends at the largest share.
  const TrainSummary never = run("never", 0.05);
  EXPECT_EQ(never.forgetting.size(), 7u);
  EXPECT_NEAR(never.init_blend, 0.9, 1e-9);
  EXPECT_NEAR(never.forgetting.back().second, 1.1, 1e-4);
}

// Fine-tuning with optim.freeze_batch_norm: every BatchNorm's running statistics are the
// initial model's, bit for bit, while the weights (BatchNorm's scale and shift among them)
// learn; without it the same training moves the statistics.
TEST_F(EarlyStopping, FrozenBatchNormKeepsTheInitialModelsStatistics) {
  SaveInitialModel(5);
  config_.init_model = (dir_ / "init").string();
  config_.validation.every = 0;  // the last model, not the best evaluated
  config_.optim.max_steps = 3;
  config_.optim.lr = 1e-3;
  auto buffers = [](const fs::path& dir) {
    std::map<std::string, torch::Tensor> out;
    for (const auto& b : net::LoadModel(dir)->named_buffers()) {
      if (b.key().find("running_") != std::string::npos) out[b.key()] = b.value().clone();
    }
    return out;
  };
  auto weights = [](const fs::path& dir) {
    std::map<std::string, torch::Tensor> out;
    for (const auto& p : net::LoadModel(dir)->named_parameters()) out[p.key()] = p.value().clone();
    return out;
  };
  const auto before = buffers(dir_ / "init");
  const auto w0 = weights(dir_ / "init");
  ASSERT_FALSE(before.empty());
  config_.optim.freeze_batch_norm = true;
  RunTraining(config_, dir_ / "frozen", false, quiet_);
  config_.optim.freeze_batch_norm = false;
  RunTraining(config_, dir_ / "free", false, quiet_);
  const auto frozen = buffers(dir_ / "frozen" / "model");
  const auto free = buffers(dir_ / "free" / "model");
  ASSERT_EQ(frozen.size(), before.size());
  int moved = 0;
  for (const auto& [name, value] : before) {
    EXPECT_TRUE(torch::equal(frozen.at(name), value)) << name;
    if (!torch::equal(free.at(name), value)) ++moved;
  }
  EXPECT_EQ(moved, static_cast<int>(before.size()));
  const auto w = weights(dir_ / "frozen" / "model");
  int learned = 0, bn_learned = 0;
  for (const auto& [name, value] : w0) {
    if (torch::equal(w.at(name), value)) continue;
    ++learned;
    if (name.find("bn") != std::string::npos) ++bn_learned;
  }
  EXPECT_GT(learned, static_cast<int>(w0.size()) / 2);
  EXPECT_GT(bn_learned, 0);
}

// optim.train_pose false: the pose encoder's and decoder's weights and BatchNorm statistics are
// the initial model's, bit for bit, while the depth network learns (its weights and its
// statistics move); without an initial model it is refused.
TEST_F(EarlyStopping, AFrozenPoseNetworkKeepsTheInitialWeightsWhileDepthLearns) {
  SaveInitialModel(8);
  config_.validation.every = 0;
  config_.optim.max_steps = 3;
  config_.optim.lr = 1e-3;
  config_.optim.train_pose = false;
  EXPECT_THROW(RunTraining(config_, dir_ / "no_init", false, quiet_), ConfigError);
  config_.init_model = (dir_ / "init").string();
  RunTraining(config_, dir_ / "out", false, quiet_);
  net::DevNet before = net::LoadModel(dir_ / "init");
  net::DevNet after = net::LoadModel(dir_ / "out" / "model");
  auto tensors = [](net::DevNet& m) {
    std::map<std::string, torch::Tensor> out;
    for (const auto& p : m->named_parameters()) out[p.key()] = p.value();
    for (const auto& b : m->named_buffers()) out[b.key()] = b.value();
    return out;
  };
  const auto t0 = tensors(before);
  const auto t1 = tensors(after);
  ASSERT_EQ(t0.size(), t1.size());
  int pose = 0, depth = 0, depth_moved = 0;
  for (const auto& [name, value] : t0) {
    if (name.rfind("pose_", 0) == 0) {
      ++pose;
      EXPECT_TRUE(torch::equal(t1.at(name), value)) << name;
    } else {
      ++depth;
      if (!torch::equal(t1.at(name), value)) ++depth_moved;
    }
  }
  EXPECT_GT(pose, 0);
  EXPECT_GT(depth_moved, depth / 2);
}

// loss.distillation: the same training moves the replayed frames' depth away from the initial
// model's less with the term than without it, and logs the term; without an initial model or
// a replay it is refused.
TEST_F(EarlyStopping, DistillationKeepsTheReplayedFramesDepthNearTheInitialModels) {
  SaveInitialModel(6);
  config_.validation.every = 0;
  config_.optim.max_steps = 12;
  config_.optim.lr = 1e-3;
  config_.data.replay_fraction = 0.5;
  config_.data.replay_root = (dir_ / "data").string();
  config_.loss.distillation = 1.0;
  // The BatchNorms on the initial statistics: the depth compared below (inference mode) is then
  // the function the term acted on in training, not also four steps of running statistics.
  config_.optim.freeze_batch_norm = true;
  EXPECT_THROW(RunTraining(config_, dir_ / "no_init", false, quiet_), ConfigError);
  config_.init_model = (dir_ / "init").string();
  RunTraining(config_, dir_ / "with", false, quiet_);
  config_.loss.distillation = 0.0;
  RunTraining(config_, dir_ / "without", false, quiet_);

  TrainDataOptions replay;
  replay.root = config_.data.replay_root;
  const auto frames = OpenOdometryTriplets(replay);
  const Batch batch =
      MakeBatch(*frames, {0, 2, 4}, 64, 96, TrainAugmentOptions{false, false}, 1, 0);
  auto depth = [&](const fs::path& dir) {
    net::DevNet m = net::LoadModel(dir);
    m->eval();
    torch::NoGradGuard no_grad;
    auto gen = at::detail::createCPUGenerator(1);
    const net::Planes planes = net::MakePlanes(3, m->config().plane_options(), false, gen);
    return m->PredictDepth(batch.colour.select(1, 0), planes, batch.k, false).render[0].depth;
  };
  const torch::Tensor d0 = depth(dir_ / "init");
  const double with = DistillationLoss(depth(dir_ / "with" / "model"), d0, 3).item<double>();
  const double without = DistillationLoss(depth(dir_ / "without" / "model"), d0, 3).item<double>();
  EXPECT_GT(without, 0.0);
  EXPECT_LT(with, 0.5 * without) << "with " << with << ", without " << without;
  int logged = 0;
  for (const auto& line : ReadTextLines(dir_ / "with" / "train_log.jsonl")) {
    if (line.text.empty()) continue;
    const auto j = nlohmann::json::parse(line.text);
    if (j.contains("distillation") && j.at("distillation").get<double>() > 0) ++logged;
  }
  EXPECT_GT(logged, 0);
}

TEST_F(EarlyStopping, AStoppedRunResumesToTheSameBestModel) {
  config_.data.replay_fraction = 0.25;  // with replay too
  config_.data.replay_root = (dir_ / "data").string();
  const TrainSummary whole = RunTraining(config_, dir_ / "whole", false, quiet_);
  TrainHooks stop_at_3 = quiet_;
  int64_t steps = 0;
  stop_at_3.on_step = [&](int64_t, double) { ++steps; };
  stop_at_3.stop_requested = [&] { return steps == 3; };
  const TrainSummary stopped = RunTraining(config_, dir_ / "split", false, stop_at_3);
  ASSERT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.stop_reason, "signal");
  const TrainSummary resumed = RunTraining(config_, dir_ / "split", true, quiet_);
  EXPECT_EQ(resumed.validation_before, whole.validation_before);
  EXPECT_EQ(resumed.validation_best, whole.validation_best);
  EXPECT_EQ(resumed.best_step, whole.best_step);
  EXPECT_EQ(Validations(dir_ / "split" / "train_log.jsonl"),
            Validations(dir_ / "whole" / "train_log.jsonl"));
  // (EXPECT_TRUE, not EXPECT_EQ: gtest would diff two binaries.)
  const bool same = ReadTextFile(dir_ / "split" / "model" / "model.pt") ==
                    ReadTextFile(dir_ / "whole" / "model" / "model.pt");
  EXPECT_TRUE(same) << "the resumed run's best model differs";
}

}  // namespace
}  // namespace devo::train
