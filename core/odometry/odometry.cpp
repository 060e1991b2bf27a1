#include "core/odometry/odometry.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/common/log.h"

namespace devo {
using nlohmann::json;
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

json PoseJson(const Pose& p) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(p(r, c));
  return a;
}

Pose PoseFromJson(const json& a) {
  Pose p = Pose::Identity();
  size_t i = 0;
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index c = 0; c < 4; ++c) p(r, c) = a.at(i++).get<double>();
  }
  return p;
}

}  // namespace

Odometry::Odometry(const RunConfig& config, const DepthPoseModel* model,
                   const PinholeCamera& camera, std::unique_ptr<WindowRefiner> refiner)
    : config_(config), model_(model), camera_(camera), refiner_(std::move(refiner)) {
  const int w = std::min(config.work_width, camera.width);
  const int h =
      static_cast<int>(std::lround(camera.height * static_cast<double>(w) / camera.width));
  work_camera_ = camera.Resized(w, h);
  DEVO_CHECK(model_ != nullptr, "the odometry needs a model");
}

cv::Mat Odometry::ToWork(const cv::Mat& image) const {
  if (image.cols == work_camera_.width && image.rows == work_camera_.height) return image;
  cv::Mat out;
  cv::resize(image, out, cv::Size(work_camera_.width, work_camera_.height), 0, 0,
             image.type() == CV_32FC1 ? cv::INTER_NEAREST : cv::INTER_AREA);
  return out;
}

void Odometry::PrepareKeyframeImages(const FrameInput& in, WindowEntry* e) {
  e->bgr = ToWork(in.bgr);
  cv::Mat grey;
  cv::cvtColor(e->bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(e->data.grey, CV_32F);
  if (config_.oracle_depth) {
    if (in.oracle_depth_m.empty()) {
      throw IoError(
          fmt::format("frame {}", in.index), 0,
          "oracle depth asked for, but the sequence has no ground-truth depth (depth_2/)");
    }
    e->data.depth_m = ToWork(in.oracle_depth_m).clone();
    e->data.uncertainty_m = cv::Mat();
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const DepthPrediction d = model_->PredictDepth(e->bgr, work_camera_);
    times_.depth_ms += MsSince(t0);
    ++times_.depth_calls;
    e->data.depth_m = d.depth_m;
    e->data.uncertainty_m = d.uncertainty_m;
    if (config_.network_scale != 1.0) {
      e->data.depth_m.convertTo(e->data.depth_m, -1, config_.network_scale);
      if (!e->data.uncertainty_m.empty()) {
        e->data.uncertainty_m.convertTo(e->data.uncertainty_m, -1, config_.network_scale);
      }
    }
  }
}

void Odometry::Track(const FrameInput& in) {
  DEVO_CHECK(in.index == records_.size(), "frames must come in order");
  // First what only the network and the raw chain decide (this may run while the previous
  // window is still being refined) ...
  FrameRecord rec;
  bool keyframe = false;
  double motion_a = 1, motion_b = 0;  // the pose network's brightness change prev -> cur
  if (records_.empty()) {
    keyframe = true;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const MotionPrediction m = model_->PredictMotion(prev_bgr_, in.bgr);
    times_.pose_ms += MsSince(t0);
    ++times_.pose_calls;
    Pose cur_from_prev = m.second_from_first;
    cur_from_prev.topRightCorner<3, 1>() *= config_.network_scale;
    const Pose prev_from_cur = InverseRigid(cur_from_prev);
    const FrameRecord& prev = records_.back();
    rec.raw_world_from_cam = prev.raw_world_from_cam * prev_from_cur;
    rec.anchor = prev.anchor;
    rec.anchor_from_frame = prev.anchor_from_frame * prev_from_cur;
    motion_a = std::max(m.a, 1e-3);
    motion_b = m.b;
    const double moved = rec.anchor_from_frame.topRightCorner<3, 1>().norm();
    const double turned =
        RotationAngleRad(rec.anchor_from_frame.topLeftCorner<3, 3>()) * 180.0 / M_PI;
    keyframe = in.index - rec.anchor >= static_cast<size_t>(config_.keyframe.max_gap) ||
               moved >= config_.keyframe.min_translation_m ||
               turned >= config_.keyframe.min_rotation_deg;
  }
  WindowEntry e;
  if (keyframe) {
    e.frame = in.index;
    PrepareKeyframeImages(in, &e);
  }
  // ... then what depends on the refined keyframes.
  JoinRefine();
  double a = 1, b = 0;
  if (!records_.empty()) {
    // a I_cur + b ~ I_prev (intensities in [0, 1]) with I = a_i R + b_i (grey levels).
    a = prev_a_ / motion_a;
    b = (prev_b_ - 255.0 * motion_b) / motion_a;
  }
  if (keyframe) {
    Pose world_from_cam = Pose::Identity();
    if (!records_.empty()) {
      world_from_cam = keyframes_.at(rec.anchor).world_from_cam * rec.anchor_from_frame;
      e.data.prior_prev_from_this = rec.anchor_from_frame;
      e.data.has_prior = !window_.empty() && window_.back().frame == rec.anchor;
    }
    e.data.world_from_cam = world_from_cam;
    e.data.a = a;
    e.data.b = b;
    if (config_.refine_options.depth_scale == "chained" && !window_.empty()) {
      e.data.log_depth_scale = window_.back().data.log_depth_scale;  // the scale carried on
    }
    keyframes_[in.index] = {world_from_cam, a, b, e.data.log_depth_scale};
    window_.push_back(std::move(e));
    rec.anchor = in.index;
    rec.anchor_from_frame = Pose::Identity();
    while (window_.size() > static_cast<size_t>(config_.window)) FinaliseFront();
  }
  records_.push_back(rec);
  prev_bgr_ = in.bgr;
  prev_a_ = a;  // a refinement of this keyframe's window replaces them when it is joined
  prev_b_ = b;
  if (keyframe && config_.refine && window_.size() >= 2) {
    StartRefine();
    if (!config_.overlap) JoinRefine();
  }
}

void Odometry::StartRefine() {
  DEVO_CHECK(!pending_.valid(), "one refinement at a time");
  pending_problem_ = RefineProblem();
  pending_problem_.camera = work_camera_;
  for (const auto& e : window_) pending_problem_.frames.push_back(e.data);  // shallow headers
  pending_problem_.frames.front().has_prior = false;
  // "window": the gauge keyframe's depth is taken at the network's scale, the window's scale.
  if (config_.refine_options.depth_scale == "window") {
    pending_problem_.frames.front().log_depth_scale = 0.0;
  }
  pending_frame_ = window_.back().frame;
  // Nothing the worker reads (the window's images and depths, the problem) changes until
  // JoinRefine: new keyframes are prepared outside the window and pushed after the join.
  pending_ = std::async(std::launch::async, [this] {
    const auto t0 = std::chrono::steady_clock::now();
    RefineDone done;
    done.summary = refiner_->Refine(&pending_problem_);
    done.ms = MsSince(t0);
    return done;
  });
}

void Odometry::JoinRefine() {
  if (!pending_.valid()) return;
  const RefineDone done = pending_.get();
  const RefineSummary& s = done.summary;
  const RefineProblem& problem = pending_problem_;
  DEVO_CHECK(window_.size() == problem.frames.size() && window_.back().frame == pending_frame_,
             "the window changed while it was being refined");
  if (s.usable) {
    for (size_t i = 0; i < window_.size(); ++i) {
      window_[i].data.world_from_cam = problem.frames[i].world_from_cam;
      window_[i].data.a = problem.frames[i].a;
      window_[i].data.b = problem.frames[i].b;
      // The gauge keeps the scale it had when its pose was last refined (the map's).
      if (i > 0) window_[i].data.log_depth_scale = problem.frames[i].log_depth_scale;
      keyframes_[window_[i].frame] = {problem.frames[i].world_from_cam, problem.frames[i].a,
                                      problem.frames[i].b, window_[i].data.log_depth_scale};
    }
  }
  // The refined keyframe is the last frame tracked: the next frame's brightness chains on it.
  prev_a_ = keyframes_.at(pending_frame_).a;
  prev_b_ = keyframes_.at(pending_frame_).b;
  log::Debug(fmt::format(
      "window ending at frame {}: {} points, cost {:.4g} -> {:.4g}, {} "
      "iterations{}{}",
      pending_frame_, s.points, s.initial_cost, s.final_cost, s.iterations,
      s.init_yaw_deg != 0 || s.init_pitch_deg != 0
          ? fmt::format(", started {:+g} deg of yaw and {:+g} of pitch off the prediction",
                        s.init_yaw_deg, s.init_pitch_deg)
          : "",
      s.usable ? "" : " (not used: " + s.message + ")"));
  summaries_.push_back(s);
  times_.refine_ms += done.ms;
  ++times_.refine_calls;
  pending_problem_ = RefineProblem();
}

void Odometry::FinaliseFront() {
  WindowEntry& e = window_.front();
  if (on_final_keyframe) {
    const auto t0 = std::chrono::steady_clock::now();
    FinalKeyframe f;
    f.frame = e.frame;
    f.world_from_cam = keyframes_.at(e.frame).world_from_cam;
    f.bgr = e.bgr;
    // The map fuses the depth at the scale the refinement found for it.
    const double scale = std::exp(keyframes_.at(e.frame).log_depth_scale);
    if (scale != 1.0) {
      e.data.depth_m.convertTo(f.depth_m, -1, scale);
      if (!e.data.uncertainty_m.empty()) e.data.uncertainty_m.convertTo(f.uncertainty_m, -1, scale);
    } else {
      f.depth_m = e.data.depth_m;
      f.uncertainty_m = e.data.uncertainty_m;
    }
    f.camera = work_camera_;
    on_final_keyframe(f);
    times_.map_ms += MsSince(t0);
    ++times_.map_calls;
  }
  window_.erase(window_.begin());
}

void Odometry::Finish() {
  JoinRefine();
  while (!window_.empty()) FinaliseFront();
}

std::vector<Pose> Odometry::RefinedPoses() const {
  // A frame between keyframes k0 and k1 hangs on k0 by the pose network's chain. The
  // refinement moved k1 relative to k0 by the correction D = ref(k0_from_k1) raw(k0_from_k1)^-1;
  // the frame takes the share of D its raw distance from k0 gives it, so that its steps agree
  // with the refined keyframes' (without it the whole correction lands on the step into k1,
  // and consecutive steps alternate between the network's scale and the refinement's).
  const size_t n = records_.size();
  std::vector<size_t> next_keyframe(n, n);
  for (size_t i = n; i-- > 0;) {
    if (records_[i].anchor == i) {
      next_keyframe[i] = i;
    } else if (i + 1 < n) {
      next_keyframe[i] = next_keyframe[i + 1];
    }
  }
  std::vector<Pose> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const FrameRecord& r = records_[i];
    const Pose& k0 = keyframes_.at(r.anchor).world_from_cam;
    const size_t k1 = next_keyframe[i];
    if (r.anchor == i || k1 >= n) {  // a keyframe, or frames after the last one
      out.push_back(k0 * r.anchor_from_frame);
      continue;
    }
    const Pose raw_k0_k1 =
        InverseRigid(records_[r.anchor].raw_world_from_cam) * records_[k1].raw_world_from_cam;
    const Pose ref_k0_k1 = InverseRigid(k0) * keyframes_.at(k1).world_from_cam;
    const Pose d = ref_k0_k1 * InverseRigid(raw_k0_k1);
    const double span = raw_k0_k1.topRightCorner<3, 1>().norm();
    const double alpha =
        span > 1e-9 ? r.anchor_from_frame.topRightCorner<3, 1>().norm() / span
                    : static_cast<double>(i - r.anchor) / static_cast<double>(k1 - r.anchor);
    out.push_back(k0 * MotionShare(d, std::clamp(alpha, 0.0, 1.0)) * r.anchor_from_frame);
  }
  return out;
}

std::vector<Pose> Odometry::RawPoses() const {
  std::vector<Pose> out;
  out.reserve(records_.size());
  for (const auto& r : records_) out.push_back(r.raw_world_from_cam);
  return out;
}

std::string Odometry::SaveState() {
  JoinRefine();
  json j;
  j["format"] = "devo-odometry-state-1";
  json frames = json::array();
  for (const auto& r : records_) {
    frames.push_back({{"anchor", r.anchor},
                      {"anchor_from_frame", PoseJson(r.anchor_from_frame)},
                      {"raw", PoseJson(r.raw_world_from_cam)}});
  }
  j["frames"] = frames;
  json kfs = json::array();
  for (const auto& [frame, k] : keyframes_) {
    kfs.push_back({{"frame", frame},
                   {"pose", PoseJson(k.world_from_cam)},
                   {"a", k.a},
                   {"b", k.b},
                   {"log_depth_scale", k.log_depth_scale}});
  }
  j["keyframes"] = kfs;
  json win = json::array();
  for (const auto& e : window_) {
    win.push_back({{"frame", e.frame},
                   {"prior", PoseJson(e.data.prior_prev_from_this)},
                   {"has_prior", e.data.has_prior}});
  }
  j["window"] = win;
  j["prev_a"] = prev_a_;
  j["prev_b"] = prev_b_;
  j["times"] = {{"depth_ms", times_.depth_ms},         {"pose_ms", times_.pose_ms},
                {"refine_ms", times_.refine_ms},       {"map_ms", times_.map_ms},
                {"depth_calls", times_.depth_calls},   {"pose_calls", times_.pose_calls},
                {"refine_calls", times_.refine_calls}, {"map_calls", times_.map_calls}};
  json sums = json::array();
  for (const auto& s : summaries_) {
    sums.push_back({{"initial_cost", s.initial_cost},
                    {"final_cost", s.final_cost},
                    {"iterations", s.iterations},
                    {"usable", s.usable},
                    {"points", s.points},
                    {"init_yaw_deg", s.init_yaw_deg},
                    {"init_pitch_deg", s.init_pitch_deg}});
  }
  j["refine_summaries"] = sums;
  return j.dump();
}

void Odometry::RestoreState(const std::string& text,
                            const std::function<FrameInput(size_t)>& load) {
  const json j = json::parse(text);
  if (j.at("format").get<std::string>() != "devo-odometry-state-1") {
    throw IoError("state.json", 0, "not a devo odometry state");
  }
  records_.clear();
  for (const auto& f : j.at("frames")) {
    FrameRecord r;
    r.anchor = f.at("anchor").get<size_t>();
    r.anchor_from_frame = PoseFromJson(f.at("anchor_from_frame"));
    r.raw_world_from_cam = PoseFromJson(f.at("raw"));
    records_.push_back(r);
  }
  keyframes_.clear();
  for (const auto& k : j.at("keyframes")) {
    keyframes_[k.at("frame").get<size_t>()] = {PoseFromJson(k.at("pose")), k.at("a").get<double>(),
                                               k.at("b").get<double>(),
                                               k.value("log_depth_scale", 0.0)};
  }
  window_.clear();
  const StageTimes saved_times{
      j.at("times").at("depth_ms").get<double>(),  j.at("times").at("pose_ms").get<double>(),
      j.at("times").at("refine_ms").get<double>(), j.at("times").at("map_ms").get<double>(),
      j.at("times").at("depth_calls").get<int>(),  j.at("times").at("pose_calls").get<int>(),
      j.at("times").at("refine_calls").get<int>(), j.at("times").at("map_calls").get<int>()};
  for (const auto& w : j.at("window")) {
    WindowEntry e;
    e.frame = w.at("frame").get<size_t>();
    PrepareKeyframeImages(load(e.frame), &e);
    const KeyframeState& k = keyframes_.at(e.frame);
    e.data.world_from_cam = k.world_from_cam;
    e.data.a = k.a;
    e.data.b = k.b;
    e.data.log_depth_scale = k.log_depth_scale;
    e.data.prior_prev_from_this = PoseFromJson(w.at("prior"));
    e.data.has_prior = w.at("has_prior").get<bool>();
    window_.push_back(std::move(e));
  }
  times_ = saved_times;
  prev_a_ = j.at("prev_a").get<double>();
  prev_b_ = j.at("prev_b").get<double>();
  summaries_.clear();
  for (const auto& s : j.at("refine_summaries")) {
    RefineSummary r;
    r.initial_cost = s.at("initial_cost").get<double>();
    r.final_cost = s.at("final_cost").get<double>();
    r.iterations = s.at("iterations").get<int>();
    r.usable = s.at("usable").get<bool>();
    r.points = s.at("points").get<int>();
    r.init_yaw_deg = s.value("init_yaw_deg", 0.0);  // absent in states written before them
    r.init_pitch_deg = s.value("init_pitch_deg", 0.0);
    summaries_.push_back(r);
  }
  if (!records_.empty()) prev_bgr_ = load(records_.size() - 1).bgr;
}

}  // namespace devo
