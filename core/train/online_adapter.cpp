#include "core/train/online_adapter.h"

#include <torch/torch.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#ifdef __linux__
#include <sys/resource.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <future>
#include <random>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/net/checkpoint.h"
#include "core/net/depth_pose_model.h"
#include "core/net/inference_network.h"
#include "core/train/batch_loader.h"
#include "core/train/objective.h"
#include "core/train/triplet_dataset.h"

namespace devo::train {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The newest frames of an update's buffer whose depth, before and after, fixes the scale.
constexpr size_t kScaleFrames = 1;

uint64_t Mix(uint64_t seed, uint64_t k) {
  // splitmix64 of seed + k: independent streams for the updates.
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (k + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct BufferedFrame {
  size_t index = 0;
  cv::Mat bgr;  ///< at the network resolution, never changed once in the buffer
};

// The triplets of a snapshot of the buffer (centres with both neighbours present).
class BufferTriplets : public TripletDataset {
 public:
  BufferTriplets(std::vector<BufferedFrame> frames, const PinholeCamera& camera)
      : frames_(std::move(frames)), camera_(camera) {
    for (size_t i = 1; i + 1 < frames_.size(); ++i) {
      if (frames_[i - 1].index + 1 == frames_[i].index &&
          frames_[i].index + 1 == frames_[i + 1].index) {
        centres_.push_back(i);
      }
    }
  }
  size_t size() const override { return centres_.size(); }
  Triplet Load(size_t index) const override {
    const size_t c = centres_.at(index);
    Triplet t;
    t.bgr = {frames_[c].bgr, frames_[c - 1].bgr, frames_[c + 1].bgr};
    t.camera = camera_;
    t.id = fmt::format("frame {}", frames_[c].index);
    return t;
  }
  std::string Describe() const override {
    return fmt::format("online buffer: {} triplets", centres_.size());
  }
  const std::vector<BufferedFrame>& frames() const { return frames_; }

 private:
  std::vector<BufferedFrame> frames_;
  PinholeCamera camera_;
  std::vector<size_t> centres_;
};

// The tensors an update changes, by name: the trained submodules' parameters and buffers.
std::vector<std::pair<std::string, torch::Tensor>> TrainedTensors(net::DevNet& model,
                                                                  const std::string& parts) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  auto add = [&](const std::string& prefix, torch::nn::Module& m) {
    for (const auto& p : m.named_parameters()) out.emplace_back(prefix + p.key(), p.value());
    for (const auto& b : m.named_buffers()) out.emplace_back(prefix + b.key(), b.value());
  };
  if (parts == "all") {
    add("", *model);
  } else {
    add("depth_decoder.", model->decoder_module());
    add("pose_decoder.", *model->pose_decoder);
  }
  return out;
}

std::vector<torch::Tensor> CloneTensors(
    const std::vector<std::pair<std::string, torch::Tensor>>& named) {
  std::vector<torch::Tensor> out;
  out.reserve(named.size());
  for (const auto& [name, t] : named) out.push_back(t.detach().clone());
  return out;
}

void WriteTensors(const fs::path& path,
                  const std::vector<std::pair<std::string, torch::Tensor>>& named,
                  const std::vector<torch::Tensor>& values) {
  torch::serialize::OutputArchive archive;
  for (size_t i = 0; i < named.size(); ++i) archive.write(named[i].first, values[i]);
  std::ostringstream bytes;
  archive.save_to(bytes);
  WriteFileAtomically(path, bytes.str());
}

std::vector<torch::Tensor> ReadTensors(
    const fs::path& path, const std::vector<std::pair<std::string, torch::Tensor>>& named) {
  if (!fs::exists(path)) throw IoError(path, 0, "online adaptation weights not found");
  std::vector<torch::Tensor> out;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path.string());
    for (const auto& [name, like] : named) {
      torch::Tensor t;
      archive.read(name, t);
      if (t.sizes() != like.sizes()) {
        throw IoError(path, 0, fmt::format("{} has another shape than the model's", name));
      }
      out.push_back(t);
    }
  } catch (const c10::Error& e) {
    throw IoError(
        path, 0,
        fmt::format("cannot read online adaptation weights: {}", e.what_without_backtrace()));
  }
  return out;
}

void Assign(const std::vector<std::pair<std::string, torch::Tensor>>& named,
            const std::vector<torch::Tensor>& values) {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < named.size(); ++i) named[i].second.copy_(values[i]);
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

// The files an update's worker writes into the state folder when it ends: the trained tensors
// after update `ordinal` (1, 2, ...) and Adam's state after it. A saved state names the ones it
// needs; none is written on the tracker's thread.
fs::path WeightsFile(const fs::path& dir, int64_t ordinal) {
  return dir / fmt::format("update_{}.pt", ordinal);
}
fs::path OptimizerFile(const fs::path& dir, int64_t ordinal) {
  return dir / fmt::format("optimizer_{}.pt", ordinal);
}
// The ordinal in a name WeightsFile or OptimizerFile made, or -1.
int64_t OrdinalOf(const std::string& name) {
  for (const char* prefix : {"update_", "optimizer_"}) {
    const std::string p(prefix);
    if (name.rfind(p, 0) != 0 || name.size() <= p.size() + 3) continue;
    if (name.substr(name.size() - 3) != ".pt") continue;
    const std::string digits = name.substr(p.size(), name.size() - p.size() - 3);
    if (digits.find_first_not_of("0123456789") != std::string::npos) continue;
    return std::stoll(digits);
  }
  return -1;
}

}  // namespace

struct OnlineAdapter::Impl {
  OnlineAdaptOptions options;
  size_t total_frames = 0;                                     ///< the run's; 0: unbounded
  fs::path state_dir;                                          ///< empty: no state is kept
  DepthPoseModel* model = nullptr;                             ///< the tracker's
  PinholeCamera net_camera;                                    ///< at the network resolution
  net::DevNet train{nullptr};                                  ///< the training copy
  std::vector<std::pair<std::string, torch::Tensor>> trained;  ///< its changing tensors
  std::unique_ptr<torch::optim::Adam> optimizer;
  TrainLossOptions loss;
  TrainAugmentOptions augment;
  std::deque<BufferedFrame> buffer;

  // Between updates the training copy holds the weights the tracker uses (a swap takes the
  // copy's weights; a dropped update puts them back), so an update always starts from `live`
  // and Adam's state after the update before it: a saved state needs no file of its own.
  std::vector<torch::Tensor> live;  ///< the weights the tracker uses (the trained tensors')
  int64_t live_ordinal = 0;         ///< the update they come from; 0: the model's own
  int64_t applied = 0;              ///< updates swapped in or dropped: Adam's state is after it
  /// The update in flight or finished and not yet swapped in: what starts it again.
  struct Launch {
    int64_t ordinal = 0;         ///< 1, 2, ... in the order updates start (names its files)
    int64_t key = 0;             ///< its sampling's key (the swap frame / every_frames)
    std::vector<size_t> frames;  ///< the buffer's frames it trains on
  };
  Launch launch;
  std::vector<int64_t> saved_ordinals;  ///< the files the state saved last needs

  struct Result {
    std::unique_ptr<net::InferenceNetwork> network;
    std::vector<torch::Tensor> values;  ///< the trained tensors after the update
    double scale_ratio = 1.0;           ///< old depth / new depth on the newest frames
    double loss = std::nan("");
    int steps = 0;
    double seconds = 0;
  };
  /// The network the last swap retired (the worker reuses it; only touched between updates).
  std::unique_ptr<net::InferenceNetwork> spare;
  std::future<Result> in_flight;
  bool pending = false;    ///< an update was started whose weights are not swapped in yet
  bool collected = false;  ///< the pending update is done and in `done`
  Result done;             ///< the finished pending update (after Collect; its network set)
  OnlineAdaptStats stats;  ///< of the updates swapped in or dropped (and the waits)

  std::vector<BufferedFrame> Snapshot() const { return {buffer.begin(), buffer.end()}; }

  BufferedFrame MakeFrame(size_t index, const cv::Mat& bgr) const {
    DEVO_CHECK(bgr.type() == CV_8UC3, "online adaptation needs CV_8UC3 frames");
    const int w = model->spec().width, h = model->spec().height;
    BufferedFrame f;
    f.index = index;
    if (bgr.cols == w && bgr.rows == h) {
      f.bgr = bgr.clone();
    } else {
      cv::resize(bgr, f.bgr, cv::Size(w, h), 0, 0,
                 bgr.cols > w ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    return f;
  }

  // Median, over the newest frames, of the per-pixel median depth ratio (`before` / `after`).
  static double ScaleRatio(const std::vector<torch::Tensor>& before,
                           const std::vector<torch::Tensor>& after) {
    std::vector<double> ratios;
    for (size_t i = 0; i < before.size(); ++i) {
      const torch::Tensor r = (before[i] / after[i].clamp_min(1e-6)).flatten();
      ratios.push_back(r.median().item<double>());
    }
    return Median(ratios);
  }

  std::vector<torch::Tensor> AnchorDepths(const BufferTriplets& data) {
    torch::NoGradGuard no_grad;
    train->eval();
    std::vector<torch::Tensor> out;
    const auto& frames = data.frames();
    const size_t n = std::min(kScaleFrames, frames.size());
    const net::Planes planes = net::MakePlanes(1, train->config().plane_options(), false);
    const auto h = static_cast<int>(train->config().height);
    const auto w = static_cast<int>(train->config().width);
    for (size_t i = frames.size() - n; i < frames.size(); ++i) {
      const torch::Tensor image = ImageTensor(frames[i].bgr, h, w).unsqueeze(0);
      const net::DepthOutputs d = train->PredictDepth(image, planes, net_camera.fx, net_camera.fy,
                                                      net_camera.cx, net_camera.cy, false);
      out.push_back(d.render[0].depth.detach().clone());
    }
    return out;
  }

  Result RunUpdate(const Launch& job, const std::shared_ptr<BufferTriplets>& data) {
    const auto t0 = std::chrono::steady_clock::now();
#ifdef __linux__
    // The tracker first: the worker thread runs at a lower priority (its own nice value), on
    // what the tracker's threads leave; the tracker waits at a swap frame when that was not
    // enough. (A failure leaves the priority as it is, which changes timing, not results.)
    if (options.nice > 0) setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), options.nice);
#endif
#ifdef _OPENMP
    // This thread's own OpenMP team size (LibTorch's backend). at::set_num_threads would also
    // change the process-wide count the tracker's thread reads.
    omp_set_num_threads(options.threads);
#endif
    Result r;
    const std::vector<torch::Tensor> before = AnchorDepths(*data);

    train->train();
    if (options.parts == "decoders") {
      train->depth_encoder->eval();  // BatchNorm statistics stay the original's
      train->pose_encoder->eval();
    }
    std::mt19937_64 rng(Mix(options.seed, static_cast<uint64_t>(job.key)));
    const size_t n = data->size();
    const int64_t h = train->config().height, w = train->config().width;
    for (int s = 0; s < options.steps; ++s) {
      std::vector<size_t> indices;
      // The newest triplet first in every update, the rest drawn from the buffer.
      if (s == 0) indices.push_back(n - 1);
      while (indices.size() < static_cast<size_t>(options.batch_size)) {
        indices.push_back(std::uniform_int_distribution<size_t>(0, n - 1)(rng));
      }
      const int64_t tag = job.key * options.steps + s;
      const Batch batch = MakeBatch(*data, indices, static_cast<int>(h), static_cast<int>(w),
                                    augment, Mix(options.seed ^ 0x5EEDULL, 0), tag);
      auto gen = at::detail::createCPUGenerator(Mix(options.seed ^ 0xA5A5ULL, tag));
      const net::Planes planes = TrainingPlanes(train->config(), options.batch_size, gen);
      LossTerms terms = ComputeLoss(train, batch, planes, loss);
      const double total = terms.total.item<double>();
      if (s == 0) r.loss = total;
      optimizer->zero_grad();
      if (!std::isfinite(total)) continue;
      terms.total.backward();
      if (!GradientsFinite(train)) {
        optimizer->zero_grad();
        continue;
      }
      optimizer->step();
      ++r.steps;
    }
    const std::vector<torch::Tensor> after = AnchorDepths(*data);
    r.scale_ratio = ScaleRatio(before, after);
    r.values = CloneTensors(trained);
    if (options.parts == "decoders" && spare != nullptr) {
      // The encoders never change: the network the last swap retired takes the decoders.
      r.network = std::move(spare);
      net::RefreshDecoders(train, *r.network);
    } else {
      r.network = net::MakeInferenceNetwork(train, model->options().channels_last);
    }
    if (!state_dir.empty()) {
      // What a saved state names once this update is swapped in (or dropped): written here,
      // off the tracker's thread, before the tracker can take the result.
      WriteTensors(WeightsFile(state_dir, job.ordinal), trained, r.values);
      std::ostringstream bytes;
      torch::save(*optimizer, bytes);
      WriteFileAtomically(OptimizerFile(state_dir, job.ordinal), bytes.str());
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

  void Collect() {
    if (!in_flight.valid()) return;
    const auto t0 = std::chrono::steady_clock::now();
    done = in_flight.get();
    collected = true;
    stats.wait_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  static void Count(const Result& r, OnlineAdaptStats* s) {
    s->worker_seconds += r.seconds;
    s->steps += r.steps;
    s->losses.push_back(r.loss);
  }

  void Swap() {
    Collect();
    if (!pending || !collected) return;
    Count(done, &stats);
    if (std::isfinite(done.scale_ratio) && done.scale_ratio > 0) {
      spare = model->ReplaceNetwork(std::move(done.network));
      model->OverrideMetresPerUnit(model->metres_per_unit() * done.scale_ratio);
      live = std::move(done.values);
      live_ordinal = launch.ordinal;
      stats.scale_change *= done.scale_ratio;
      ++stats.swaps;
    } else {
      // No depth to compare on (blank frames): the tracker keeps its weights; the training
      // copy goes back to them so the two do not part.
      log::Warn("online adaptation: an update gave no usable depth; its weights are dropped");
      Assign(trained, live);
      spare = std::move(done.network);
    }
    applied = launch.ordinal;
    pending = false;
    collected = false;
    done = Result{};
  }

  void Begin(Launch job, const std::shared_ptr<BufferTriplets>& data) {
    pending = true;
    collected = false;
    launch = std::move(job);
    in_flight =
        std::async(std::launch::async, [this, job = launch, data] { return RunUpdate(job, data); });
  }

  void Start(int64_t key) {
    auto data = std::make_shared<BufferTriplets>(Snapshot(), net_camera);
    if (data->size() == 0) return;  // too few consecutive frames yet
    ++stats.updates;
    Launch job;
    job.ordinal = stats.updates;
    job.key = key;
    for (const auto& f : data->frames()) job.frames.push_back(f.index);
    Begin(std::move(job), data);
  }

  // Removes this adapter's files that neither the state being saved nor the one before it
  // names, leaving those an update in flight may be writing.
  void Prune(const std::vector<int64_t>& keep) {
    std::vector<int64_t> needed = keep;
    needed.insert(needed.end(), saved_ordinals.begin(), saved_ordinals.end());
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(state_dir, ec)) {
      const int64_t k = OrdinalOf(e.path().filename().string());
      if (k < 0 || (pending && k >= launch.ordinal)) continue;
      if (std::find(needed.begin(), needed.end(), k) == needed.end()) fs::remove(e.path(), ec);
    }
    saved_ordinals = keep;
  }
};

OnlineAdapter::OnlineAdapter(const fs::path& model_dir, const OnlineAdaptOptions& options,
                             const PinholeCamera& camera, DepthPoseModel* model,
                             size_t total_frames, const fs::path& state_dir)
    : impl_(std::make_unique<Impl>()) {
  DEVO_CHECK(model != nullptr, "online adaptation needs the run's model");
  Impl& m = *impl_;
  m.options = options;
  m.total_frames = total_frames;
  m.state_dir = state_dir;
  m.model = model;
  m.loss.scales = options.scales;
  // "photometric": no source depth is rendered (L_d and M_o need it): half the cost.
  m.loss.depth_consistency = options.objective == "full";
  m.loss.occlusion_mask = options.objective == "full";
  m.train = net::LoadModel(model_dir);
  const ModelSpec& spec = model->spec();
  m.net_camera = PinholeCamera{camera}.Resized(spec.width, spec.height);
  m.trained = TrainedTensors(m.train, options.parts);
  std::vector<torch::Tensor> params;
  if (options.parts == "all") {
    params = m.train->parameters();
  } else {
    for (auto& p : m.train->parameters()) p.set_requires_grad(false);
    for (auto* sub : {&m.train->decoder_module(),
                      static_cast<torch::nn::Module*>(m.train->pose_decoder.get())}) {
      for (auto& p : sub->parameters()) {
        p.set_requires_grad(true);
        params.push_back(p);
      }
    }
  }
  m.optimizer = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(options.lr));
  m.live = CloneTensors(m.trained);
}

OnlineAdapter::~OnlineAdapter() {
  if (impl_ && impl_->in_flight.valid()) {
    try {
      impl_->in_flight.wait();
    } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor stops, it does not report
    }
  }
}

void OnlineAdapter::AddFrame(size_t index, const cv::Mat& bgr) {
  Impl& m = *impl_;
  m.buffer.push_back(m.MakeFrame(index, bgr));
  while (m.buffer.size() > static_cast<size_t>(m.options.buffer_frames)) m.buffer.pop_front();
}

void OnlineAdapter::AfterFrame(size_t frames_done) {
  const auto every = static_cast<size_t>(impl_->options.every_frames);
  if (frames_done == 0 || frames_done % every != 0) return;
  impl_->Swap();
  // The next swap frame would come at or after the end: no frame would use the update's
  // weights, so it is not started (it would only take cores from the last frames and make
  // the run wait for it at the end).
  if (impl_->total_frames > 0 && frames_done + every >= impl_->total_frames) return;
  impl_->Start(static_cast<int64_t>(frames_done / every));
}

void OnlineAdapter::Wait() { impl_->Collect(); }

std::string OnlineAdapter::SaveState() {
  Impl& m = *impl_;
  DEVO_CHECK(!m.state_dir.empty(), "online adaptation was made without a state folder");
  // Nothing is waited for and nothing large is written: an update in flight is saved as what
  // starts it again (its frames; the weights and Adam's state it started from are the files
  // of the update before it, which that update's worker wrote).
  json frames = json::array();
  for (const auto& f : m.buffer) frames.push_back(f.index);
  const OnlineAdaptStats& s = m.stats;
  json j{{"format", 2},
         {"metres_per_unit", m.model->metres_per_unit()},
         {"live_update", m.live_ordinal},
         {"applied_updates", m.applied},
         {"buffer", frames},
         {"stats",
          {{"updates", s.updates},
           {"swaps", s.swaps},
           {"steps", s.steps},
           {"worker_seconds", s.worker_seconds},
           {"wait_seconds", s.wait_seconds},
           {"losses", s.losses},
           {"scale_change", s.scale_change}}}};
  if (m.pending) {
    j["pending"] = {
        {"ordinal", m.launch.ordinal}, {"key", m.launch.key}, {"frames", m.launch.frames}};
  } else {
    j["pending"] = nullptr;
  }
  m.Prune({m.live_ordinal, m.applied});
  return j.dump();
}

void OnlineAdapter::RestoreState(const std::string& text,
                                 const std::function<cv::Mat(size_t)>& load) {
  Impl& m = *impl_;
  DEVO_CHECK(!m.state_dir.empty(), "online adaptation was made without a state folder");
  const json j = json::parse(text);
  if (j.value("format", 0) != 2) {
    throw IoError(m.state_dir, 0,
                  "this online adaptation state was written by an earlier devo (format 1: "
                  "live.pt, train.pt): it cannot be resumed by this one; run the sequence again "
                  "without --resume");
  }
  m.live_ordinal = j.at("live_update").get<int64_t>();
  m.applied = j.at("applied_updates").get<int64_t>();
  if (m.live_ordinal > 0) {
    // The tracker's weights: the original model with an update's tensors put in; the training
    // copy holds them too (an update starts from them).
    Assign(m.trained, ReadTensors(WeightsFile(m.state_dir, m.live_ordinal), m.trained));
    m.live = CloneTensors(m.trained);
    m.spare = m.model->ReplaceNetwork(
        net::MakeInferenceNetwork(m.train, m.model->options().channels_last));
  }
  m.model->OverrideMetresPerUnit(j.at("metres_per_unit").get<double>());
  if (m.applied > 0) {
    const fs::path file = OptimizerFile(m.state_dir, m.applied);
    if (!fs::exists(file)) throw IoError(file, 0, "online adaptation optimiser state not found");
    try {
      torch::serialize::InputArchive archive;
      archive.load_from(file.string());
      m.optimizer->load(archive);
    } catch (const c10::Error& e) {
      throw IoError(file, 0,
                    fmt::format("cannot read the optimiser state: {}", e.what_without_backtrace()));
    }
  }
  m.buffer.clear();
  for (const auto& i : j.at("buffer")) AddFrame(i.get<size_t>(), load(i.get<size_t>()));
  const json& s = j.at("stats");
  m.stats.updates = s.at("updates").get<int64_t>();
  m.stats.swaps = s.at("swaps").get<int64_t>();
  m.stats.steps = s.at("steps").get<int64_t>();
  m.stats.worker_seconds = s.at("worker_seconds").get<double>();
  m.stats.wait_seconds = s.at("wait_seconds").get<double>();
  m.stats.losses = s.at("losses").get<std::vector<double>>();
  m.stats.scale_change = s.at("scale_change").get<double>();
  m.saved_ordinals = {m.live_ordinal, m.applied};
  const json& p = j.at("pending");
  if (p.is_null()) return;
  // The update that was in flight starts again, as it started then.
  Impl::Launch job;
  job.ordinal = p.at("ordinal").get<int64_t>();
  job.key = p.at("key").get<int64_t>();
  job.frames = p.at("frames").get<std::vector<size_t>>();
  std::vector<BufferedFrame> frames;
  for (const size_t i : job.frames) {
    const auto in = std::find_if(m.buffer.begin(), m.buffer.end(),
                                 [i](const BufferedFrame& f) { return f.index == i; });
    // A frame older than the buffer's frames now is read again (and resized as then).
    frames.push_back(in != m.buffer.end() ? *in : m.MakeFrame(i, load(i)));
  }
  m.Begin(std::move(job), std::make_shared<BufferTriplets>(std::move(frames), m.net_camera));
}

OnlineAdaptStats OnlineAdapter::stats() const {
  OnlineAdaptStats s = impl_->stats;
  // A finished update not yet swapped in (after Wait) counts for what it did.
  if (impl_->pending && impl_->collected) Impl::Count(impl_->done, &s);
  return s;
}

}  // namespace devo::train
