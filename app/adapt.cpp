#include "app/adapt.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/depth_items.h"
#include "app/source_tree.h"
#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/config/config_reader.h"
#include "core/eval/depth_metrics.h"
#include "core/net/depth_pose_model.h"
#include "core/synth/synthetic_sequence.h"
#include "core/train/trainer.h"
#include "core/train/triplet_dataset.h"

namespace devo::app {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The replay: a synthetic sequence of the world generator the bundled model was trained on
// (its default look, a training seed), at the model's resolution.
constexpr uint64_t kReplaySeed = 11;
constexpr int kReplayFrames = 60;
constexpr int kAnchorFrames = 20;
// The forgetting check (forgetting_budget): every fourth frame of eight sequences of the same
// world that the bundled model never saw (it trained on seeds 11-22; 101, 102 and 301-303 are
// the figures' held-out seeds), 200 images. Eight, because the check must resolve a 3 % rise:
// one street's rise varies by some 6 points from another's (measured on these seeds: -1.5 to
// +17.5 % for one adapted model), so three seeds' mean is +-3.6 points and eight's +-2.2.
const std::vector<uint64_t> kCheckSeeds = {23, 24, 25, 26, 27, 28, 29, 30};
constexpr int kCheckFrames = 100;
constexpr int kCheckEvery = 4;  // (the record's text says "fourth")

TrainDataOptions TargetData(const AdaptRequest& r) {
  TrainDataOptions d;
  d.camera = r.camera;
  d.root = r.sequence.string();
  if (fs::is_directory(r.sequence / fmt::format("image_{:02d}", r.camera) / "data")) {
    d.kind = "kitti_raw_drive";
    if (!r.seq.empty()) throw ConfigError("--seq", 0, "a KITTI raw drive folder takes no --seq");
    return d;
  }
  d.kind = "odometry";
  if (!r.seq.empty()) {
    d.sequences = {r.seq};
  } else if (fs::is_directory(r.sequence / "sequences")) {
    throw ConfigError(r.sequence, 0, "is a dataset root: name the sequence with --seq");
  }
  return d;
}

// Synthetic sequences of the model's training world (default look), one a seed (named by it),
// at the model's resolution, in work/name (kept from an earlier call: --resume).
fs::path RenderSynthetic(const fs::path& work, const std::string& name,
                         const std::vector<uint64_t>& seeds, int frames, const ModelSpec& spec) {
  fs::path root = work / name;
  if (fs::exists(root / "poses" / (std::to_string(seeds.back()) + ".txt"))) return root;
  log::Info(fmt::format("rendering {} {} frames (synthetic seed{} {}, {}x{}) into {}",
                        frames * static_cast<int>(seeds.size()), name, seeds.size() > 1 ? "s" : "",
                        fmt::join(seeds, ", "), spec.width, spec.height, root.string()));
  const fs::path tmp = work / (name + ".partial");
  fs::remove_all(tmp);
  for (const uint64_t seed : seeds) {
    SynthOptions o;
    o.frames = frames;
    o.seed = seed;
    o.sequence = std::to_string(seed);
    o.width = spec.width;
    o.height = spec.height;
    WriteKittiSequence(SyntheticSequence(o), tmp);
  }
  fs::remove_all(root);
  fs::rename(tmp, root);
  return root;
}

// Abs Rel (eval-depth's protocol: median scaling, Garg crop, 80 m) of a model folder on the
// forgetting check's frames.
class ForgettingCheck {
 public:
  ForgettingCheck(const fs::path& root, const InferenceOptions& inference)
      : items_(DepthItems(root, "", {}, kCheckEvery)), inference_(inference) {
    for (const auto& item : items_) {
      images_.push_back(item.image());
      depths_.push_back(item.depth());
    }
  }
  size_t frames() const { return items_.size(); }
  double AbsRel(const fs::path& model_dir) const {
    const DepthPoseModel model = DepthPoseModel::Load(model_dir, inference_);
    std::vector<DepthErrors> per_image;
    for (size_t i = 0; i < items_.size(); ++i) {
      const cv::Mat pred = model.PredictDepth(images_[i], items_[i].camera).depth_m;
      per_image.push_back(ComputeDepthErrors(depths_[i], pred, DepthEvalOptions{}));
    }
    const DepthErrors pooled = PoolDepthErrors(per_image);  // images without valid depth skipped
    if (pooled.images == 0) throw DataError("adapt: the forgetting check has no valid depth");
    return pooled.abs_rel;
  }

 private:
  std::vector<DepthItem> items_;
  std::vector<cv::Mat> images_, depths_;
  InferenceOptions inference_;
};

double Median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

struct Anchor {
  double metres_per_unit = 0, low = 0, high = 0;
  size_t frames = 0;
};

// The adapted model's metres per unit that gives it the original model's metric depth on the
// sequence: the median over frames of each frame's median per-pixel ratio.
Anchor AnchorScale(const train::TripletDataset& target, const DepthPoseModel& original,
                   DepthPoseModel& adapted) {
  adapted.OverrideMetresPerUnit(1.0);
  std::vector<double> ratios;
  const size_t n = std::min<size_t>(kAnchorFrames, target.size());
  for (size_t i = 0; i < n; ++i) {
    const train::Triplet t = target.Load(i * target.size() / n);
    const cv::Mat a = original.PredictDepth(t.bgr[0], t.camera).depth_m;
    const cv::Mat b = adapted.PredictDepth(t.bgr[0], t.camera).depth_m;
    std::vector<double> r;
    r.reserve(a.total());
    for (int y = 0; y < a.rows; ++y) {
      for (int x = 0; x < a.cols; ++x) {
        const double da = a.at<float>(y, x), db = b.at<float>(y, x);
        if (da > 0 && db > 0 && std::isfinite(da) && std::isfinite(db)) r.push_back(da / db);
      }
    }
    if (!r.empty()) ratios.push_back(Median(std::move(r)));
  }
  if (ratios.empty()) throw DataError("adapt: no valid depth to anchor the scale to");
  std::sort(ratios.begin(), ratios.end());
  Anchor anchor;
  anchor.frames = ratios.size();
  anchor.metres_per_unit = Median(ratios);
  anchor.low = ratios[ratios.size() / 4];
  anchor.high = ratios[(3 * ratios.size()) / 4];
  return anchor;
}

json ForgettingRecord(const TrainConfig& config, const train::TrainSummary& s, size_t frames) {
  if (s.forgetting.empty()) return json{{"budget", 0}};
  json tried = json::array();
  for (const auto& [share, abs_rel] : s.forgetting) {
    tried.push_back({{"init_blend", share}, {"abs_rel", abs_rel}});
  }
  return json{{"check", fmt::format("Abs Rel (median scaling) on {} frames of synthetic seeds "
                                    "{} (every fourth frame), the original model's training "
                                    "world, unseen by it",
                                    frames, fmt::join(kCheckSeeds, ", "))},
              {"budget", config.forgetting_budget},
              {"original_abs_rel", s.forgetting_initial},
              {"bound", s.forgetting_initial * (1 + config.forgetting_budget)},
              {"tried", tried}};
}

}  // namespace

TrainConfig AdaptDefaults() {
  ConfigReader reader = ConfigReader::FromFile(SourceTree() / "configs" / "adapt.yaml");
  return ReadTrainConfig(reader);
}

AdaptResult Adapt(const AdaptRequest& r) {
  const fs::path work = r.work.empty() ? fs::path(r.out.string() + ".adapt") : r.work;
  if (!r.resume && fs::exists(r.out)) {
    throw ConfigError(r.out, 0, "exists already: choose another --out (or remove it)");
  }
  if (fs::weakly_canonical(r.out) == fs::weakly_canonical(r.model)) {
    throw ConfigError(r.out, 0, "--out must differ from --model (the model is left unchanged)");
  }
  TrainConfig config = AdaptDefaults();
  if (!r.config.empty()) {
    ConfigReader reader = ConfigReader::FromFile(r.config);
    config = ReadTrainConfig(reader, config);
  }
  const TrainDataOptions target = TargetData(r);
  config.data.kind = target.kind;
  config.data.root = target.root;
  config.data.sequences = target.sequences;
  config.data.camera = target.camera;
  config.init_model = r.model.string();
  if (r.steps >= 0) config.optim.max_steps = r.steps;
  if (r.minutes >= 0) config.optim.max_minutes = r.minutes;
  if (r.threads > 0) config.optim.threads = r.threads;

  InferenceOptions inference;
  inference.threads = config.optim.threads;
  const DepthPoseModel original = DepthPoseModel::Load(r.model, inference);
  config.final_storage = original.spec().storage;
  const auto dataset = train::OpenTriplets(config.data);  // checks the sequence before work
  fs::create_directories(work);
  if (config.data.replay_fraction > 0 && config.data.replay_root.empty()) {
    config.data.replay_root =
        RenderSynthetic(work, "replay", {kReplaySeed}, kReplayFrames, original.spec()).string();
  }
  std::optional<ForgettingCheck> check;
  if (config.forgetting_budget > 0 && config.init_blend > 0) {
    check.emplace(RenderSynthetic(work, "check", kCheckSeeds, kCheckFrames, original.spec()),
                  inference);
  }
  log::Info(fmt::format(
      "adapting {} to {} ({}), at most {} steps{}", r.model.string(), r.sequence.string(),
      dataset->Describe(), config.optim.max_steps,
      config.optim.max_minutes > 0 ? fmt::format(" or {} minutes", config.optim.max_minutes) : ""));
  train::TrainHooks hooks;
  hooks.stop_requested = r.stop_requested;
  if (check) hooks.forgetting_error = [&](const fs::path& dir) { return check->AbsRel(dir); };
  const train::TrainSummary s = train::RunTraining(config, work, r.resume, hooks);
  AdaptResult result;
  result.steps = s.steps;
  result.stopped = s.stopped;
  if (s.stopped) return result;

  DepthPoseModel adapted = DepthPoseModel::Load(s.model_dir, inference);
  const Anchor anchor = AnchorScale(*dataset, original, adapted);
  const double from_scale = original.spec().metres_per_unit;
  const std::string source = fmt::format(
      "devo adapt: the original model's depth on {} frames of {} (median ratio, quartiles "
      "{:.4g}..{:.4g}){}",
      anchor.frames, r.sequence.string(), anchor.low, anchor.high,
      from_scale > 0 ? fmt::format("; the original's scale: {}", original.spec().scale_source)
                     : "; the original model had no metric scale, so this is its network unit");
  json record{
      {"adapted_on",
       {{"sequence", r.sequence.string()},
        {"seq", r.seq},
        {"camera", r.camera},
        {"data", dataset->Describe()}}},
      {"from_model", r.model.string()},
      {"from_step", original.spec().step},
      {"steps", s.steps},
      {"best_step", s.best_step},
      {"stop_reason", s.stop_reason},
      {"loss_before", s.validation_before},
      {"loss_after", s.validation_final},
      {"loss_best_adapted", s.validation_best},
      {"validation", {{"samples", config.validation.samples}, {"every", config.validation.every}}},
      {"replay",
       {{"fraction", config.data.replay_fraction},
        {"root", config.data.replay_root},
        {"distillation", config.loss.distillation}}},
      {"init_blend", s.init_blend},
      {"optim", {{"lr", config.optim.lr}, {"batch_size", config.optim.batch_size}}},
      {"forgetting", ForgettingRecord(config, s, check ? check->frames() : 0)},
      {"seconds", s.seconds},
      {"scale",
       {{"metres_per_unit", anchor.metres_per_unit},
        {"from_model_metres_per_unit", from_scale},
        {"anchor_frames", anchor.frames},
        {"quartiles", {anchor.low, anchor.high}}}},
      {"protocol",
       "adapted on the frames it is then run on: its figures follow another protocol than "
       "the paper's (trained on KITTI 00-08, tested on unseen 09-10) and are reported apart"}};
  const fs::path tmp = r.out.string() + ".partial";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  for (const auto& f : fs::directory_iterator(s.model_dir))
    fs::copy(f.path(), tmp / f.path().filename());
  DepthPoseModel::WriteScale(tmp, anchor.metres_per_unit, source);
  WriteFileAtomically(tmp / "adapt.json", record.dump(2) + "\n");
  fs::remove_all(r.out);
  fs::rename(tmp, r.out);
  // The training folder keeps its log, config and summary; the weights are in OUT now.
  for (const char* heavy : {"checkpoints", "best", "model", "replay", "check"}) {
    fs::remove_all(work / heavy);
  }

  result.model_dir = r.out;
  result.best_step = s.best_step;
  result.loss_before = s.validation_before;
  result.loss_after = s.validation_final;
  result.metres_per_unit = anchor.metres_per_unit;
  result.seconds = s.seconds;
  result.stop_reason = s.stop_reason;
  return result;
}

}  // namespace devo::app
