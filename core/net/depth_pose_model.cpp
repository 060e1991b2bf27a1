#include "core/net/depth_pose_model.h"

#include <torch/torch.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include <fmt/format.h>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/net/checkpoint.h"
#include "core/net/inference_network.h"
#include "core/net/weight_import.h"

namespace devo {

struct DepthPoseModel::Impl {
  net::DevNet model{nullptr};
  ModelSpec spec;
  InferenceOptions options;
  double scale = 1.0;  ///< metres per network unit applied to depth and translation
  torch::Tensor planes_depth, planes_disparity;
  // One reusable input buffer per role: no per-frame allocation of the network input.
  torch::Tensor image_buffer, pair_buffer;
};

DepthPoseModel::DepthPoseModel() : impl_(std::make_unique<Impl>()) {}
DepthPoseModel::DepthPoseModel(DepthPoseModel&&) noexcept = default;
DepthPoseModel& DepthPoseModel::operator=(DepthPoseModel&&) noexcept = default;
DepthPoseModel::~DepthPoseModel() = default;

namespace {

// CV_8UC3 BGR (any size) -> RGB float in [0, 1], resized (area when shrinking), written into
// `dst` ([1, 3, H, W] slice) without allocating a new tensor.
void FillInput(const cv::Mat& bgr, int width, int height, const torch::Tensor& dst) {
  cv::Mat resized;
  if (bgr.cols == width && bgr.rows == height) {
    resized = bgr;
  } else {
    cv::resize(bgr, resized, cv::Size(width, height), 0, 0,
               bgr.cols > width ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  cv::Mat rgb;
  cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
  cv::Mat f;
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  const torch::Tensor hwc = torch::from_blob(f.data, {height, width, 3}, torch::kFloat32);
  dst.copy_(hwc.permute({2, 0, 1}));
}

// A freshly initialised model of `spec` (seeded); a bad spec is a ConfigError.
net::DevNet NewModel(const ModelSpec& spec, uint64_t seed) {
  const net::DevNetConfig config = net::ConfigFromSpec(spec);
  try {
    config.Validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError("model", 0, e.what());
  }
  torch::manual_seed(seed);
  return net::DevNet(config);
}

// Eval mode, BatchNorms folded, channels-last where asked: a model for inference only (it is
// never trained or saved).
void PrepareForInference(net::DevNet& model, bool channels_last) {
  model->eval();
  model->FoldBatchNorm();
  if (channels_last) net::ToChannelsLast(*model);
}

}  // namespace

namespace net {

std::unique_ptr<InferenceNetwork> MakeInferenceNetwork(DevNet& trained, bool channels_last) {
  TORCH_CHECK(!trained->folded(), "MakeInferenceNetwork needs an unfolded (trainable) model");
  auto out = std::make_unique<InferenceNetwork>();
  out->model = CopyModel(trained);
  PrepareForInference(out->model, channels_last);
  return out;
}

void RefreshDecoders(DevNet& trained, InferenceNetwork& network) {
  TORCH_CHECK(network.model->config().planes == trained->config().planes &&
                  network.model->config().decoder == trained->config().decoder,
              "RefreshDecoders needs networks of one architecture");
  torch::NoGradGuard no_grad;
  auto copy = [](torch::nn::Module& from, torch::nn::Module& to) {
    auto dst_p = to.named_parameters();
    for (const auto& p : from.named_parameters()) dst_p[p.key()].copy_(p.value());
    auto dst_b = to.named_buffers();
    for (const auto& b : from.named_buffers()) dst_b[b.key()].copy_(b.value());
  };
  copy(trained->decoder_module(), network.model->decoder_module());
  copy(*trained->pose_decoder, *network.model->pose_decoder);
}

}  // namespace net

DepthPoseModel DepthPoseModel::Load(const std::filesystem::path& dir,
                                    const InferenceOptions& options) {
  if (options.threads < 1) throw ConfigError("threads", 0, "must be at least 1");
  torch::set_num_threads(options.threads);
  DepthPoseModel m;
  m.impl_->model = net::LoadModel(dir, &m.impl_->spec);
  if (m.impl_->spec.metres_per_unit > 0) {
    m.impl_->scale = m.impl_->spec.metres_per_unit;
  } else {
    log::Warn(
        fmt::format("{}: no metres_per_unit: depth and translation stay in network units "
                    "(find the scale with `devo calibrate`)",
                    (dir / "meta.json").string()));
  }
  m.impl_->options = options;
  PrepareForInference(m.impl_->model, options.channels_last);
  const net::Planes planes =
      net::MakePlanes(1, net::ConfigFromSpec(m.impl_->spec).plane_options(), false);
  m.impl_->planes_depth = planes.depth;
  m.impl_->planes_disparity = planes.disparity;
  const auto layout =
      options.channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  m.impl_->image_buffer = torch::empty({1, 3, m.impl_->spec.height, m.impl_->spec.width},
                                       torch::TensorOptions().memory_format(layout));
  m.impl_->pair_buffer = torch::empty({1, 6, m.impl_->spec.height, m.impl_->spec.width},
                                      torch::TensorOptions().memory_format(layout));
  return m;
}

void DepthPoseModel::CreateUntrained(const std::filesystem::path& dir, const ModelSpec& spec,
                                     uint64_t seed) {
  net::DevNet model = NewModel(spec, seed);
  net::SaveModel(dir, model, spec);
}

DepthPoseModel::ImportSummary DepthPoseModel::ImportMonodepth2(
    const std::filesystem::path& converted_dir, const std::filesystem::path& out_dir,
    const ModelSpec& spec, uint64_t seed, bool released_near_to_far) {
  net::DevNet model = NewModel(spec, seed);
  const net::ImportReport report =
      net::ImportMonodepth2Weights(converted_dir, model,
                                   released_near_to_far ? net::ReleasedPlaneOrder::kNearToFar
                                                        : net::ReleasedPlaneOrder::kFarToNear);
  ModelSpec saved = spec;
  saved.note = (spec.decoder == "released" ? "imported from DevNet's released weights in "
                                           : "imported from Monodepth2-style weights in ") +
               converted_dir.string();
  net::SaveModel(out_dir, model, saved);
  return {static_cast<int>(report.copied.size()), static_cast<int>(report.partial.size()),
          report.skipped};
}

const ModelSpec& DepthPoseModel::spec() const { return impl_->spec; }

const InferenceOptions& DepthPoseModel::options() const { return impl_->options; }

std::unique_ptr<net::InferenceNetwork> DepthPoseModel::ReplaceNetwork(
    std::unique_ptr<net::InferenceNetwork> network) {
  DEVO_CHECK(network != nullptr && network->model->folded(),
             "ReplaceNetwork needs a network made by MakeInferenceNetwork");
  DEVO_CHECK(net::SpecFromConfig(network->model->config()).width == impl_->spec.width &&
                 net::SpecFromConfig(network->model->config()).height == impl_->spec.height &&
                 network->model->config().planes == impl_->spec.planes,
             "ReplaceNetwork needs a network of the model's own architecture");
  std::swap(impl_->model, network->model);
  return network;
}

double DepthPoseModel::metres_per_unit() const { return impl_->scale; }

void DepthPoseModel::OverrideMetresPerUnit(double metres_per_unit) {
  DEVO_CHECK(metres_per_unit > 0 && std::isfinite(metres_per_unit),
             "the metres per unit must be positive");
  impl_->scale = metres_per_unit;
}

void DepthPoseModel::WriteScale(const std::filesystem::path& dir, double metres_per_unit,
                                const std::string& source) {
  DEVO_CHECK(metres_per_unit > 0 && std::isfinite(metres_per_unit),
             "the metres per unit must be positive");
  ModelSpec spec = net::ReadModelSpec(dir);
  spec.metres_per_unit = metres_per_unit;
  spec.scale_source = source;
  net::WriteModelSpec(dir, spec);
}

PinholeCamera DepthPoseModel::DefaultCamera(int width, int height) const {
  const ModelSpec& s = impl_->spec;
  return {s.fx_norm * width,
          s.fy_norm * height,
          s.cx_norm * width - 0.5,
          s.cy_norm * height - 0.5,
          width,
          height};
}

DepthPrediction DepthPoseModel::PredictDepth(const cv::Mat& bgr,
                                             const PinholeCamera& camera) const {
  DEVO_CHECK(bgr.type() == CV_8UC3 && !bgr.empty(), "PredictDepth needs a CV_8UC3 image");
  const ModelSpec& s = impl_->spec;
  const PinholeCamera net_cam = camera.width == s.width && camera.height == s.height
                                    ? camera
                                    : PinholeCamera{camera}.Resized(s.width, s.height);
  torch::InferenceMode guard;
  FillInput(bgr, s.width, s.height, impl_->image_buffer[0]);
  net::Planes planes{impl_->planes_depth, impl_->planes_disparity};
  const net::DepthOutputs out = impl_->model->PredictDepth(
      impl_->image_buffer, planes, net_cam.fx, net_cam.fy, net_cam.cx, net_cam.cy, false);
  auto to_mat = [&](const torch::Tensor& t) {
    const torch::Tensor c = t[0][0].contiguous();
    cv::Mat small(s.height, s.width, CV_32FC1, c.data_ptr<float>());
    cv::Mat full;
    if (bgr.cols == s.width && bgr.rows == s.height) {
      full = small.clone();
    } else {
      cv::resize(small, full, bgr.size(), 0, 0, cv::INTER_LINEAR);
    }
    if (impl_->scale != 1.0) full *= impl_->scale;
    return full;
  };
  return {to_mat(out.render[0].depth), to_mat(out.render[0].uncertainty)};
}

MotionPrediction DepthPoseModel::PredictMotion(const cv::Mat& first_bgr,
                                               const cv::Mat& second_bgr) const {
  DEVO_CHECK(first_bgr.type() == CV_8UC3 && second_bgr.type() == CV_8UC3,
             "PredictMotion needs CV_8UC3 images");
  const ModelSpec& s = impl_->spec;
  torch::InferenceMode guard;
  FillInput(first_bgr, s.width, s.height, impl_->pair_buffer[0].narrow(0, 0, 3));
  FillInput(second_bgr, s.width, s.height, impl_->pair_buffer[0].narrow(0, 3, 3));
  const net::PoseOutput p = impl_->model->PredictPose(impl_->pair_buffer);
  const torch::Tensor m = net::TransformFromParameters(p.axis_angle, p.translation, false)[0]
                              .to(torch::kFloat64)
                              .contiguous();
  MotionPrediction out;
  const double* d = m.data_ptr<double>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.second_from_first(r, c) = d[r * 4 + c];
  }
  out.second_from_first.topRightCorner<3, 1>() *= impl_->scale;
  out.a = p.a[0].item<double>();
  out.b = p.b[0].item<double>();
  return out;
}

}  // namespace devo
