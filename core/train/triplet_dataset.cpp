#include "core/train/triplet_dataset.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "core/common/error.h"
#include "core/io/kitti_odometry.h"
#include "core/io/kitti_raw.h"

namespace devo::train {
namespace fs = std::filesystem;
namespace {

class OdometryTriplets final : public TripletDataset {
 public:
  explicit OdometryTriplets(const TrainDataOptions& options) : step_(options.frame_step) {
    const fs::path root = options.root;
    KittiOdometryOptions open;
    open.camera = options.camera;
    if (!fs::is_directory(root / "sequences")) {
      if (!options.sequences.empty() || !fs::exists(root / "calib.txt")) {
        throw IoError(root, 0, "not a KITTI odometry root (no sequences/ folder)");
      }
      sequences_.push_back(KittiOdometrySequence::Open(root, "", open));  // one sequence folder
      AddSamples();
    }
    std::vector<std::string> ids = options.sequences;
    if (sequences_.empty() && ids.empty()) {
      for (const auto& entry : fs::directory_iterator(root / "sequences")) {
        if (entry.is_directory()) ids.push_back(entry.path().filename().string());
      }
      std::sort(ids.begin(), ids.end());
    }
    for (const auto& id : ids) {
      sequences_.push_back(KittiOdometrySequence::Open(root, id, open));
      AddSamples();
    }
    if (samples_.empty()) {
      throw ConfigError(root, 0, "no training triplets: every sequence is shorter than 3 frames");
    }
  }
  size_t size() const override { return samples_.size(); }
  Triplet Load(size_t index) const override {
    const auto [s, f] = samples_.at(index);
    const KittiOdometrySequence& seq = sequences_[s];
    Triplet t;
    t.bgr[0] = seq.LoadImage(f);
    t.bgr[1] = seq.LoadImage(f - step_);
    t.bgr[2] = seq.LoadImage(f + step_);
    t.camera = seq.camera();
    t.id = fmt::format("sequence {} frame {}", seq.id(), f);
    return t;
  }
  std::string Describe() const override {
    return fmt::format("odometry: {} sequence(s), {} triplets", sequences_.size(), samples_.size());
  }

 private:
  void AddSamples() {
    const auto& seq = sequences_.back();
    for (size_t f = step_; f + step_ < seq.size(); ++f) {
      samples_.emplace_back(sequences_.size() - 1, f);
    }
  }
  size_t step_;
  std::vector<KittiOdometrySequence> sequences_;
  std::vector<std::pair<size_t, size_t>> samples_;
};

// Frame f of a raw drive with its neighbours at -step and +step, the camera sized to the images.
Triplet LoadRawTriplet(const KittiRawDrive& drive, int f, int step) {
  Triplet t;
  t.bgr[0] = drive.LoadImage(f);
  t.bgr[1] = drive.LoadImage(f - step);
  t.bgr[2] = drive.LoadImage(f + step);
  t.camera = drive.camera();
  if (t.bgr[0].cols != t.camera.width || t.bgr[0].rows != t.camera.height) {
    t.camera = t.camera.Resized(t.bgr[0].cols, t.bgr[0].rows);
  }
  t.id = fmt::format("{} frame {}", drive.drive_dir().string(), f);
  return t;
}

class RawTriplets final : public TripletDataset {
 public:
  explicit RawTriplets(const TrainDataOptions& options) : step_(options.frame_step) {
    const fs::path root = options.root;
    if (options.split.empty()) {
      throw ConfigError("data.split", 0, "kitti_raw training needs a split file (data.split)");
    }
    const auto refs = ReadSplitFile(options.split);
    std::map<std::pair<std::string, int>, size_t> drive_index;
    for (const auto& ref : refs) {
      const auto key = std::make_pair(ref.folder, ref.camera);
      auto it = drive_index.find(key);
      if (it == drive_index.end()) {
        drives_.push_back(KittiRawDrive::Open(root / ref.folder, ref.camera));
        it = drive_index.emplace(key, drives_.size() - 1).first;
      }
      const auto& frames = drives_[it->second].frames();
      const auto has = [&](int f) { return std::binary_search(frames.begin(), frames.end(), f); };
      if (has(ref.frame) && has(ref.frame - step_) && has(ref.frame + step_)) {
        samples_.emplace_back(it->second, ref.frame);
      } else {
        ++skipped_;
      }
    }
    if (samples_.empty()) {
      throw ConfigError(options.split, 0, "no split entry has its frame and both neighbours");
    }
  }
  size_t size() const override { return samples_.size(); }
  Triplet Load(size_t index) const override {
    const auto [d, f] = samples_.at(index);
    return LoadRawTriplet(drives_[d], f, step_);
  }
  std::string Describe() const override {
    return fmt::format("kitti_raw: {} drive(s), {} triplets ({} split lines without neighbours)",
                       drives_.size(), samples_.size(), skipped_);
  }

 private:
  int step_;
  std::vector<KittiRawDrive> drives_;
  std::vector<std::pair<size_t, int>> samples_;
  size_t skipped_ = 0;
};

class DriveTriplets final : public TripletDataset {
 public:
  explicit DriveTriplets(const TrainDataOptions& options)
      : step_(options.frame_step), drive_(KittiRawDrive::Open(options.root, options.camera)) {
    const auto& frames = drive_.frames();
    for (int f : frames) {
      if (std::binary_search(frames.begin(), frames.end(), f - step_) &&
          std::binary_search(frames.begin(), frames.end(), f + step_)) {
        frames_.push_back(f);
      }
    }
    if (frames_.empty()) {
      throw ConfigError(options.root, 0,
                        fmt::format("no training triplets: no frame of camera {} has both "
                                    "neighbours at +-{}",
                                    options.camera, step_));
    }
  }
  size_t size() const override { return frames_.size(); }
  Triplet Load(size_t index) const override {
    return LoadRawTriplet(drive_, frames_.at(index), step_);
  }
  std::string Describe() const override {
    return fmt::format("kitti_raw_drive: {} camera {}, {} triplets",
                       drive_.drive_dir().filename().string(), drive_.camera_index(),
                       frames_.size());
  }

 private:
  int step_;
  KittiRawDrive drive_;
  std::vector<int> frames_;
};

class Mixed final : public TripletDataset {
 public:
  Mixed(const TripletDataset& target, const TripletDataset& replay, double fraction)
      : target_(target), replay_(replay), order_(replay.size()) {
    const double n = static_cast<double>(target.size());
    replayed_ =
        std::max<size_t>(1, static_cast<size_t>(std::lround(n * fraction / (1 - fraction))));
    // A fixed shuffle: neighbouring replay frames, nearly alike, fall into different epochs.
    std::iota(order_.begin(), order_.end(), size_t{0});
    std::mt19937_64 rng(kReplayShuffleSeed);
    std::shuffle(order_.begin(), order_.end(), rng);
  }
  size_t size() const override { return target_.size() + replayed_; }
  Triplet Load(size_t index) const override { return LoadInEpoch(index, 0); }
  Triplet LoadInEpoch(size_t index, int64_t epoch) const override {
    if (index < target_.size()) return target_.Load(index);
    const size_t r = index - target_.size();
    if (r >= replayed_ || epoch < 0) throw std::out_of_range("Mixed::LoadInEpoch");
    const size_t k = (static_cast<size_t>(epoch) % order_.size()) * replayed_ + r;
    Triplet t = replay_.Load(order_[k % order_.size()]);
    t.replay = true;
    return t;
  }
  std::string Describe() const override {
    return fmt::format("{} + replay of {} from {}", target_.Describe(), replayed_,
                       replay_.Describe());
  }

 private:
  static constexpr uint64_t kReplayShuffleSeed = 0x5e91a7;
  const TripletDataset& target_;
  const TripletDataset& replay_;
  std::vector<size_t> order_;  // the replay's samples, shuffled once
  size_t replayed_ = 0;
};

}  // namespace

std::unique_ptr<TripletDataset> OpenOdometryTriplets(const TrainDataOptions& options) {
  return std::make_unique<OdometryTriplets>(options);
}

std::unique_ptr<TripletDataset> OpenKittiRawTriplets(const TrainDataOptions& options) {
  return std::make_unique<RawTriplets>(options);
}

std::unique_ptr<TripletDataset> OpenKittiRawDriveTriplets(const TrainDataOptions& options) {
  return std::make_unique<DriveTriplets>(options);
}

std::unique_ptr<TripletDataset> OpenTriplets(const TrainDataOptions& options) {
  if (options.kind == "kitti_raw") return OpenKittiRawTriplets(options);
  if (options.kind == "kitti_raw_drive") return OpenKittiRawDriveTriplets(options);
  return OpenOdometryTriplets(options);
}

std::unique_ptr<TripletDataset> MixTriplets(const TripletDataset& target,
                                            const TripletDataset& replay, double replay_fraction) {
  if (!(replay_fraction > 0 && replay_fraction < 1)) {
    throw std::invalid_argument("MixTriplets: replay_fraction must be in (0, 1)");
  }
  return std::make_unique<Mixed>(target, replay, replay_fraction);
}

}  // namespace devo::train
