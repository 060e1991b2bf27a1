#include "core/train/batch_loader.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace devo::train {
namespace {

uint64_t Mix(uint64_t a, uint64_t b) {
  // splitmix64 of a combination: decorrelates neighbouring seeds.
  uint64_t z = a * 0x9E3779B97F4A7C15ULL + b + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::vector<size_t> EpochOrder(size_t n, uint64_t seed, int64_t epoch) {
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::mt19937_64 rng(Mix(seed, static_cast<uint64_t>(epoch)));
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

cv::Mat ToRgbFloat(const cv::Mat& bgr, int width, int height) {
  cv::Mat resized;
  if (bgr.cols == width && bgr.rows == height) {
    resized = bgr;
  } else {
    cv::resize(bgr, resized, cv::Size(width, height), 0, 0,
               bgr.cols > width ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  cv::Mat rgb, f;
  cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return f;
}

void CopyInto(const cv::Mat& rgb, const torch::Tensor& dst) {
  const torch::Tensor hwc = torch::from_blob(const_cast<float*>(rgb.ptr<float>()),
                                             {rgb.rows, rgb.cols, 3}, torch::kFloat32);
  dst.copy_(hwc.permute({2, 0, 1}));
}

}  // namespace

void ApplyColourJitter(const ColourJitter& j, cv::Mat* rgb) {
  DEVO_CHECK(rgb->type() == CV_32FC3, "jitter needs CV_32FC3");
  auto clamp01 = [](cv::Mat* m) {
    cv::min(*m, 1.0, *m);
    cv::max(*m, 0.0, *m);
  };
  auto grey_of = [](const cv::Mat& m) {
    cv::Mat g;
    cv::cvtColor(m, g, cv::COLOR_RGB2GRAY);
    return g;
  };
  *rgb *= j.brightness;
  clamp01(rgb);
  if (j.contrast != 1.0) {
    const double mean = cv::mean(grey_of(*rgb))[0];
    *rgb = (*rgb - cv::Scalar::all(mean)) * j.contrast + cv::Scalar::all(mean);
    clamp01(rgb);
  }
  if (j.saturation != 1.0) {
    cv::Mat g3;
    cv::cvtColor(grey_of(*rgb), g3, cv::COLOR_GRAY2RGB);
    *rgb = (*rgb - g3) * j.saturation + g3;
    clamp01(rgb);
  }
  if (j.hue != 0.0) {
    cv::Mat hsv;
    cv::cvtColor(*rgb, hsv, cv::COLOR_RGB2HSV);  // H in [0, 360)
    std::vector<cv::Mat> ch;
    cv::split(hsv, ch);
    ch[0] += j.hue * 360.0;
    for (int y = 0; y < ch[0].rows; ++y) {
      auto* p = ch[0].ptr<float>(y);
      for (int x = 0; x < ch[0].cols; ++x) p[x] = std::fmod(p[x] + 360.0F, 360.0F);
    }
    cv::merge(ch, hsv);
    cv::cvtColor(hsv, *rgb, cv::COLOR_HSV2RGB);
    clamp01(rgb);
  }
}

torch::Tensor ImageTensor(const cv::Mat& bgr, int height, int width) {
  torch::Tensor out = torch::empty({3, height, width}, torch::kFloat32);
  CopyInto(ToRgbFloat(bgr, width, height), out);
  return out;
}

Batch MakeBatch(const TripletDataset& dataset, const std::vector<size_t>& indices, int height,
                int width, const TrainAugmentOptions& augment, uint64_t seed, int64_t epoch) {
  const auto b = static_cast<int64_t>(indices.size());
  Batch batch;
  batch.colour = torch::empty({b, 3, 3, height, width});
  batch.colour_aug = torch::empty({b, 3, 3, height, width});
  batch.k = torch::zeros({b, 3, 3}, torch::kFloat64);
  batch.replay = torch::zeros({b}, torch::kBool);
  for (int64_t i = 0; i < b; ++i) {
    const size_t index = indices[static_cast<size_t>(i)];
    const Triplet t = dataset.LoadInEpoch(index, epoch);
    std::mt19937_64 rng(Mix(Mix(seed, static_cast<uint64_t>(epoch)), index));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const bool flip = augment.flip && u01(rng) < 0.5;
    const bool jitter = augment.colour_jitter && u01(rng) < 0.5;
    ColourJitter cj;
    cj.brightness = 0.8 + 0.4 * u01(rng);
    cj.contrast = 0.8 + 0.4 * u01(rng);
    cj.saturation = 0.8 + 0.4 * u01(rng);
    cj.hue = -0.1 + 0.2 * u01(rng);
    PinholeCamera cam = t.camera.Resized(width, height);
    if (flip) cam.cx = (width - 1) - cam.cx;
    torch::Tensor ki = batch.k[i];
    auto k = ki.accessor<double, 2>();
    k[0][0] = cam.fx;
    k[0][2] = cam.cx;
    k[1][1] = cam.fy;
    k[1][2] = cam.cy;
    k[2][2] = 1.0;
    for (int f = 0; f < 3; ++f) {
      if (t.bgr[f].size() != t.bgr[0].size()) {
        throw IoError(t.id, 0, "the three frames of a sample differ in size");
      }
      cv::Mat rgb = ToRgbFloat(t.bgr[f], width, height);
      if (flip) cv::flip(rgb, rgb, 1);
      CopyInto(rgb, batch.colour[i][f]);
      if (jitter) {
        cv::Mat aug = rgb.clone();
        ApplyColourJitter(cj, &aug);
        CopyInto(aug, batch.colour_aug[i][f]);
      } else {
        batch.colour_aug[i][f].copy_(batch.colour[i][f]);
      }
    }
    batch.ids.push_back(t.id);
    batch.replay[i] = t.replay;
  }
  batch.k = batch.k.to(torch::kFloat32);
  return batch;
}

BatchLoader::BatchLoader(const TripletDataset& dataset, const TrainConfig& config,
                         int64_t first_step, int shard, int shards)
    : dataset_(dataset), config_(config), next_launch_(first_step), shard_(shard), shards_(shards) {
  if (shards < 1 || shard < 0 || shard >= shards || config.optim.batch_size % shards != 0) {
    throw ConfigError("optim.batch_size", 0,
                      fmt::format("a global batch of {} cannot be split into {} equal shards",
                                  config.optim.batch_size, shards));
  }
  steps_per_epoch_ = static_cast<int64_t>(dataset.size()) / config.optim.batch_size;
  if (steps_per_epoch_ == 0) {
    throw ConfigError("optim.batch_size", 0,
                      "the batch is larger than the dataset (" + dataset.Describe() + ")");
  }
  for (int i = 0; i < config.optim.prefetch; ++i) Launch();
}

BatchLoader::~BatchLoader() {
  for (auto& f : pending_) {
    if (f.valid()) f.wait();
  }
}

std::vector<size_t> BatchLoader::IndicesOf(int64_t step) const {
  const int64_t epoch = step / steps_per_epoch_;
  const int64_t pos = step % steps_per_epoch_;
  const auto order = EpochOrder(dataset_.size(), config_.optim.seed, epoch);
  const auto bs = static_cast<size_t>(config_.optim.batch_size);
  return {order.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(pos) * bs),
          order.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(pos + 1) * bs)};
}

std::vector<size_t> BatchLoader::ShardOf(int64_t step) const {
  const std::vector<size_t> all = IndicesOf(step);
  const auto per = static_cast<std::ptrdiff_t>(all.size()) / shards_;
  return {all.begin() + shard_ * per, all.begin() + (shard_ + 1) * per};
}

void BatchLoader::Launch() {
  const int64_t step = next_launch_++;
  const std::vector<size_t> indices = ShardOf(step);
  const int64_t epoch = step / steps_per_epoch_;
  pending_.push_back(std::async(std::launch::async, [this, indices, epoch] {
    return MakeBatch(dataset_, indices, config_.model.height, config_.model.width, config_.augment,
                     config_.optim.seed, epoch);
  }));
}

Batch BatchLoader::Next() {
  std::future<Batch> f = std::move(pending_.front());
  pending_.pop_front();
  Launch();
  return f.get();
}

}  // namespace devo::train
