#include "core/odometry/odometry.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/thread_clock.h"
#include "core/odometry/keyframe_policy.h"
#include "core/refine/epipolar_search.h"
#include "core/refine/road_alignment.h"
#include "core/refine/tracking_reference.h"

namespace devo {
using nlohmann::json;
namespace {

// A rigid step with its translation scaled (a chain of steps all scaled by s is the chain's
// relative pose with its translation scaled by s).
Pose ScaledStep(Pose step, double s) {
  step.topRightCorner<3, 1>() *= s;
  return step;
}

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
                   const PinholeCamera& camera, std::unique_ptr<WindowRefiner> refiner,
                   std::unique_ptr<FrameTracker> tracker)
    : config_(config),
      model_(model),
      camera_(camera),
      refiner_(std::move(refiner)),
      tracker_(std::move(tracker)),
      height_(config.camera_height) {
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
  if (!in.depth_m.empty()) {
    DEVO_CHECK(in.depth_m.size() == e->bgr.size() && in.uncertainty_m.size() == e->bgr.size(),
               "a keyframe's saved depth must have the working size");
    e->data.depth_m = in.depth_m;
    e->data.uncertainty_m = in.uncertainty_m;
  } else if (config_.oracle_depth) {
    if (in.oracle_depth_m.empty()) {
      throw IoError(
          fmt::format("frame {}", in.index), 0,
          "oracle depth asked for, but the sequence has no ground-truth depth (depth_2/)");
    }
    e->data.depth_m = ToWork(in.oracle_depth_m).clone();
    // Exact depth: its inverse-depth prior trusts it to 1 % (the interpolation's error).
    e->data.uncertainty_m = 0.01 * e->data.depth_m;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const DepthPrediction d = model_->PredictDepth(e->bgr, work_camera_);
    times_.depth_ms += MsSince(t0);
    ++times_.depth_calls;
    e->data.depth_m = d.depth_m;
    e->data.uncertainty_m = d.uncertainty_m;
  }
  // Points and pyramid once, when the keyframe enters (the window and the tracker share them).
  const int levels = std::max(config_.refine_options.pyramid_levels, config_.tracking.levels);
  e->data.id = in.index;
  e->data.data = BuildKeyframeData(e->data.grey, e->data.depth_m, e->data.uncertainty_m,
                                   work_camera_, levels, config_.refine_options.points());
}

bool Odometry::TrackFrame(const FrameInput& in, const std::vector<PyramidLevel>* pyramid,
                          FrameRecord* rec, double* a, double* b) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuMs();
  const WindowEntry& kf = window_.back();
  DEVO_CHECK(kf.frame == rec->anchor, "frames are tracked against the newest keyframe");
  std::vector<PyramidLevel> own;
  if (pyramid == nullptr) {
    cv::Mat grey, grey_f;
    cv::cvtColor(ToWork(in.bgr), grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(grey_f, CV_32F);
    own = BuildPyramid(grey_f, work_camera_, config_.tracking.levels);
    pyramid = &own;
  }
  const KeyframeState& ks = keyframes_.at(kf.frame);
  const KeyframeData* reference = kf.data.data.get();
  if (config_.tracking.window_points) {
    if (reference_ == nullptr) {
      std::vector<ReferenceKeyframe> window;
      for (const auto& w : window_) {
        window.push_back({w.data.data.get(), keyframes_.at(w.frame).world_from_cam});
      }
      reference_ = BuildTrackingReference(window, work_camera_,
                                          std::max(config_.refine_options.cell_px / 2, 4),
                                          config_.refine_options.occlusion_threshold);
    }
    reference = reference_.get();
  }
  const TrackResult r = tracker_->Track(*reference, ks.a, ks.b, *pyramid, rec->anchor_from_frame,
                                        *a, *b, GapGuesses(in.index, *rec));
  times_.track_ms += MsSince(t0);
  times_.track_cpu_ms += ThreadCpuMs() - c0;
  ++times_.track_calls;
  if (!r.ok) {
    ++tracking_.failed;
    tracking_.failed_frames.push_back(in.index);
    log::Debug(fmt::format("frame {}: tracking failed ({}), the network's motion kept", in.index,
                           r.message));
    return false;
  }
  log::Debug(
      fmt::format("frame {}: tracked, rmse {:.2f}, inliers {:.2f}, {} points, search "
                  "{:+.0f}/{:+.0f} deg, |t| {:.3f} m (network {:.3f} m)",
                  in.index, r.rmse, r.inlier_share, r.points, r.search_yaw_deg, r.search_pitch_deg,
                  r.keyframe_from_frame.topRightCorner<3, 1>().norm(),
                  rec->anchor_from_frame.topRightCorner<3, 1>().norm()));
  ++tracking_.tracked;
  tracking_.rmse_sum += r.rmse;
  if (r.search_yaw_deg != 0 || r.search_pitch_deg != 0) ++tracking_.search_moved;
  if (r.start > 0) ++tracking_.gap_starts;
  rec->anchor_from_frame = r.keyframe_from_frame;
  *a = r.a;
  *b = r.b;
  // DSO: the error doubling against the first frame tracked on this keyframe asks for a new one.
  if (first_rmse_ <= 0) {
    first_rmse_ = r.rmse;
  } else if (r.rmse > config_.keyframe.rmse_ratio * first_rmse_) {
    next_is_keyframe_ = true;
  }
  return true;
}

bool Odometry::IsStatic(const cv::Mat& bgr) const {
  auto normalised = [&](const cv::Mat& image) {
    cv::Mat grey, small, out;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    cv::resize(grey, small, cv::Size(work_camera_.width / 4, work_camera_.height / 4), 0, 0,
               cv::INTER_AREA);
    cv::Scalar mean, stddev;
    cv::meanStdDev(small, mean, stddev);
    small.convertTo(out, CV_32F, 1.0 / std::max(stddev[0], 1e-3),
                    -mean[0] / std::max(stddev[0], 1e-3));
    return out;
  };
  cv::Mat diff;
  cv::absdiff(normalised(bgr), normalised(prev_bgr_), diff);
  return cv::mean(diff)[0] < config_.static_frame_difference;
}

std::vector<Pose> Odometry::GapGuesses(size_t index, const FrameRecord& rec) const {
  // The pose network saw the last frame read and this one, frames apart: a pair it was not
  // trained on. The constant-velocity guess carries the last step over the gap (DSO's first
  // motion hypothesis), from the last two frames read one after the other.
  if (records_.empty() || !records_.back().skipped) return {};
  size_t last = records_.size() - 1;
  while (last > 0 && records_[last].skipped) --last;
  if (last == 0 || records_[last].skipped || records_[last - 1].skipped) return {};
  auto world = [&](size_t k) {
    return keyframes_.at(records_[k].anchor).world_from_cam * records_[k].anchor_from_frame;
  };
  const Pose step = InverseRigid(world(last - 1)) * world(last);
  Pose guess = world(last);
  for (size_t k = last; k < index; ++k) guess = guess * step;
  return {InverseRigid(keyframes_.at(rec.anchor).world_from_cam) * guess};
}

void Odometry::Track(const FrameInput& in) {
  DEVO_CHECK(in.index == records_.size(), "frames must come in order");
  if (!records_.empty() && config_.min_frame_contrast > 0) {
    cv::Mat grey;
    cv::cvtColor(ToWork(in.bgr), grey, cv::COLOR_BGR2GRAY);
    cv::Scalar mean, stddev;
    cv::meanStdDev(grey, mean, stddev);
    if (stddev[0] < config_.min_frame_contrast) {
      log::Warn(
          fmt::format("frame {} is blank (grey levels {:.1f} +- {:.2f}): skipped, its pose "
                      "interpolated",
                      in.index, mean[0], stddev[0]));
      SkipFrame(in.index);
      records_.back().blank = true;
      return;
    }
  }
  if (!records_.empty() && config_.static_frame_difference > 0 && IsStatic(in.bgr)) {
    FrameRecord held = records_.back();
    held.skipped = held.blank = false;
    held.held = true;
    records_.push_back(held);
    log::Debug(fmt::format("frame {} repeats the frame before: the camera stands", in.index));
    return;
  }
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
    const Pose prev_from_cur = InverseRigid(cur_from_prev);
    const FrameRecord& prev = records_.back();
    rec.raw_world_from_cam = prev.raw_world_from_cam * prev_from_cur;
    rec.anchor = prev.anchor;
    rec.anchor_from_frame = prev.anchor_from_frame * prev_from_cur;
    motion_a = std::max(m.a, 1e-3);
    motion_b = m.b;
    rec.net_anchor_from_frame = prev.net_anchor_from_frame * prev_from_cur;
    rec.net_log_exposure = prev.net_log_exposure - std::log(motion_a);
    // The keyframe decision needs nothing the refinement in flight changes: the network's
    // motion and the newest keyframe's points at their network depth.
    const size_t gap = in.index - rec.anchor;
    if (window_.empty() || window_.back().frame != rec.anchor) {
      keyframe = gap >= static_cast<size_t>(config_.keyframe.max_gap);
    } else {
      const PointFlow flow = ComputePointFlow(*window_.back().data.data, work_camera_,
                                              InverseRigid(rec.anchor_from_frame));
      keyframe = gap >= static_cast<size_t>(config_.keyframe.max_gap) || next_is_keyframe_ ||
                 KeyframeScore(flow, rec.net_log_exposure, work_camera_, config_.keyframe) >= 1.0;
    }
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
    if (config_.refine && config_.tracking.enabled && tracker_ != nullptr && !window_.empty() &&
        window_.back().frame == rec.anchor) {
      // A keyframe's pyramid is already built (the same grey image, as deep or deeper).
      TrackFrame(in, keyframe ? &e.data.data->pyramid : nullptr, &rec, &a, &b);
    }
  }
  if (keyframe) {
    Pose world_from_cam = Pose::Identity();
    if (!records_.empty()) {
      world_from_cam = keyframes_.at(rec.anchor).world_from_cam * rec.anchor_from_frame;
      e.data.prior_prev_from_this = rec.net_anchor_from_frame;
      // The new points' depths along their epipolar lines in the keyframe before (DSO), so
      // that the window starts them inside its basin.
      if (config_.refine && config_.refine_options.epipolar_search && !config_.oracle_depth &&
          !window_.empty() && window_.back().frame == rec.anchor) {
        const KeyframeState& prev = keyframes_.at(rec.anchor);
        EpipolarOptions eo;
        eo.min_rho = 1.0 / config_.refine_options.max_depth_m;
        const EpipolarStats st =
            SearchPointDepths(e.data.data.get(), a, b, window_.back().data.data->pyramid[0], prev.a,
                              prev.b, rec.anchor_from_frame, eo);
        log::Debug(fmt::format("keyframe {}: epipolar search moved {} of {} points ({} unclear)",
                               in.index, st.moved, st.searched, st.ambiguous));
        epipolar_.searched += st.searched;
        epipolar_.moved += st.moved;
        epipolar_.ambiguous += st.ambiguous;
      }
      // The pose network's chain is the prior, unless it spans a skipped frame: it saw the
      // frames beside the gap as a pair, a motion it was not trained on.
      bool gap = false;
      for (size_t k = rec.anchor + 1; k < in.index; ++k) gap = gap || records_[k].skipped;
      e.data.has_prior = !window_.empty() && window_.back().frame == rec.anchor && !gap;
      rec.made_from_previous = rec.anchor_from_frame;
    }
    e.data.world_from_cam = world_from_cam;
    e.data.a = a;
    e.data.b = b;
    keyframes_[in.index] = {world_from_cam, a, b};
    window_.push_back(std::move(e));
    reference_.reset();  // a new newest keyframe: the tracking reference is built again
    rec.anchor = in.index;
    rec.anchor_from_frame = Pose::Identity();
    rec.net_anchor_from_frame = Pose::Identity();
    rec.net_log_exposure = 0;
    next_is_keyframe_ = false;
    first_rmse_ = 0;
    if (!config_.refine) {
      while (window_.size() > static_cast<size_t>(config_.window)) FinaliseFront();
    }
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
  // A full window: its oldest keyframe leaves after this solve, marginalised into the prior.
  pending_problem_.marginalize_front = window_.size() >= static_cast<size_t>(config_.window);
  pending_problem_.prior = prior_;
  pending_frame_ = window_.back().frame;
  // Nothing the worker reads (the window's images and depths, the problem) changes until
  // JoinRefine: new keyframes are prepared outside the window and pushed after the join.
  pending_ = std::async(std::launch::async, [this] {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    RefineDone done;
    done.summary = refiner_->Refine(&pending_problem_);
    done.ms = MsSince(t0);
    done.cpu_ms = ThreadCpuMs() - c0;
    // The leaving keyframe is final now: hand it on here, beside the next frame's network.
    if (pending_problem_.marginalize_front) {
      const bool usable = done.summary.usable;
      const RefineFrame& host = usable ? pending_problem_.frames[0] : window_.front().data;
      const RefineFrame* next = pending_problem_.frames.size() < 2 ? nullptr
                                : usable                           ? &pending_problem_.frames[1]
                                                                   : &window_[1].data;
      done.map_ms = EmitFinal(window_.front(), host.world_from_cam, host.a, host.b, next);
      done.finalised = true;
    }
    return done;
  });
}

void Odometry::JoinRefine() {
  if (!pending_.valid()) return;
  const RefineDone done = pending_.get();
  reference_.reset();  // the window moved: the tracking reference is built again
  const RefineSummary& s = done.summary;
  const RefineProblem& problem = pending_problem_;
  DEVO_CHECK(window_.size() == problem.frames.size() && window_.back().frame == pending_frame_,
             "the window changed while it was being refined");
  if (s.usable) {
    for (size_t i = 0; i < window_.size(); ++i) {
      window_[i].data.world_from_cam = problem.frames[i].world_from_cam;
      window_[i].data.a = problem.frames[i].a;
      window_[i].data.b = problem.frames[i].b;
      keyframes_[window_[i].frame] = {problem.frames[i].world_from_cam, problem.frames[i].a,
                                      problem.frames[i].b};
    }
  }
  // The refined keyframe is the last frame tracked: the next frame's brightness chains on it.
  prev_a_ = keyframes_.at(pending_frame_).a;
  prev_b_ = keyframes_.at(pending_frame_).b;
  log::Debug(fmt::format(
      "window ending at frame {}: {} points, cost {:.4g} -> {:.4g}, {} iterations, {:.1f} ms{}{}",
      pending_frame_, s.points, s.initial_cost, s.final_cost, s.iterations, done.ms,
      s.marginalized ? ", oldest keyframe marginalised" : "",
      s.usable ? "" : " (not used: " + s.message + ")"));
  summaries_.push_back(s);
  times_.refine_ms += done.ms;
  times_.refine_cpu_ms += done.cpu_ms;
  ++times_.refine_calls;
  const bool leaves = problem.marginalize_front;
  prior_ = problem.prior;
  pending_problem_ = RefineProblem();
  if (done.finalised) {
    times_.map_ms += done.map_ms;
    ++times_.map_calls;
  }
  if (leaves) {
    if (done.finalised) {
      window_.erase(window_.begin());
    } else {
      FinaliseFront();
    }
  }
}

double Odometry::EmitFinal(const WindowEntry& e, const Pose& world_from_cam, double a, double b,
                           const RefineFrame* next) {
  const auto t0 = std::chrono::steady_clock::now();
  FinalKeyframe f;
  f.frame = e.frame;
  f.world_from_cam = world_from_cam;
  f.bgr = e.bgr;
  f.depth_m = e.data.depth_m;
  f.uncertainty_m = e.data.uncertainty_m;
  f.camera = work_camera_;
  if (height_.enabled()) {
    // The road plane of its refined points gives this keyframe's scale; the step from the
    // previous final keyframe is scaled by it (so are the frames between: RefinedPoses).
    const bool first = height_.estimates().empty();  // one estimate per final keyframe
    GroundPlane plane = FitGroundPlaneToPoints(*e.data.data, work_camera_);
    std::string source = "points";
    if (config_.camera_height.road_alignment && next != nullptr && next->data) {
      // Started from the points' plane, or a level road at the height the scale so far says.
      GroundPlane start = plane;
      if (!start.found) {
        start.normal = Eigen::Vector3d::UnitY();
        start.height = config_.camera_height.height_m / height_.current();
      }
      const GroundPlane aligned =
          AlignRoadPlane(*e.data.data, a, b, *next->data, next->a, next->b,
                         InverseRigid(next->world_from_cam) * world_from_cam, start,
                         RoadRegion::Of(work_camera_), RoadAlignmentOptions());
      if (aligned.found) {
        plane = aligned;
        source = "alignment";
      } else if (!plane.found) {
        plane.reason += "; road alignment: " + aligned.reason;
      }
    }
    const double scale = height_.Add(e.frame, plane, source);
    const Pose scaled =
        first ? world_from_cam
              : last_final_scaled_ * ScaledStep(InverseRigid(last_final_) * world_from_cam, scale);
    last_final_ = world_from_cam;
    last_final_scaled_ = scaled;
    f.world_from_cam = scaled;
    f.depth_m = e.data.depth_m * scale;
    if (!f.uncertainty_m.empty()) f.uncertainty_m = e.data.uncertainty_m * scale;
  }
  if (on_final_keyframe) on_final_keyframe(f);
  return MsSince(t0);
}

void Odometry::FinaliseFront() {
  WindowEntry& e = window_.front();
  const KeyframeState& state = keyframes_.at(e.frame);
  RefineFrame next;
  if (window_.size() >= 2) {
    next = window_[1].data;  // shallow: the pyramid is shared
    const KeyframeState& s = keyframes_.at(window_[1].frame);
    next.world_from_cam = s.world_from_cam;
    next.a = s.a;
    next.b = s.b;
  }
  times_.map_ms +=
      EmitFinal(e, state.world_from_cam, state.a, state.b, window_.size() >= 2 ? &next : nullptr);
  ++times_.map_calls;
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
    const Pose& raw_k0_k1 = records_[k1].made_from_previous;  // as tracked when k1 was made
    const Pose ref_k0_k1 = InverseRigid(k0) * keyframes_.at(k1).world_from_cam;
    const Pose d = ref_k0_k1 * InverseRigid(raw_k0_k1);
    const double span = raw_k0_k1.topRightCorner<3, 1>().norm();
    const double alpha =
        span > 1e-9 ? r.anchor_from_frame.topRightCorner<3, 1>().norm() / span
                    : static_cast<double>(i - r.anchor) / static_cast<double>(k1 - r.anchor);
    out.push_back(k0 * MotionShare(d, std::clamp(alpha, 0.0, 1.0)) * r.anchor_from_frame);
  }
  InterpolateSkipped(&out);
  return ScaledChain(out);
}

std::vector<Pose> Odometry::RawPoses() const {
  std::vector<Pose> out;
  out.reserve(records_.size());
  for (const auto& r : records_) out.push_back(r.raw_world_from_cam);
  InterpolateSkipped(&out);
  return ScaledChain(out);
}

void Odometry::SkipFrame(size_t index) {
  DEVO_CHECK(index == records_.size(), "frames must come in order");
  if (records_.empty()) {
    throw IoError(fmt::format("frame {}", index), 0,
                  "the first frame cannot be skipped: a run starts from a frame it can read");
  }
  FrameRecord rec = records_.back();  // the frame before, until the output interpolates it
  rec.skipped = true;
  rec.blank = rec.held = false;
  records_.push_back(rec);
}

std::vector<size_t> Odometry::skipped_frames() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < records_.size(); ++i)
    if (records_[i].skipped && !records_[i].blank) out.push_back(i);
  return out;
}

std::vector<size_t> Odometry::static_frames() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < records_.size(); ++i)
    if (records_[i].held) out.push_back(i);
  return out;
}

bool Odometry::ShowsMotion(size_t index) const {
  const FrameRecord& r = records_.at(index);
  return !r.skipped && !r.held;
}

std::vector<size_t> Odometry::blank_frames() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < records_.size(); ++i)
    if (records_[i].blank) out.push_back(i);
  return out;
}

void Odometry::InterpolateSkipped(std::vector<Pose>* poses) const {
  const size_t n = records_.size();
  for (size_t i = 0; i < n; ++i) {
    if (!records_[i].skipped) continue;
    size_t before = i;
    while (before > 0 && records_[before].skipped) --before;
    size_t after = i;
    while (after < n && records_[after].skipped) ++after;
    if (after >= n) {
      (*poses)[i] = (*poses)[before];
      continue;
    }
    const double t = static_cast<double>(i - before) / static_cast<double>(after - before);
    const Pose& a = (*poses)[before];
    (*poses)[i] = a * MotionShare(InverseRigid(a) * (*poses)[after], t);
  }
}

std::vector<Pose> Odometry::ScaledChain(const std::vector<Pose>& poses) const {
  if (!height_.enabled() || poses.empty()) return poses;
  std::map<size_t, double> scale_of;  // final keyframe -> its scale
  const std::vector<double> smoothed = height_.Smoothed();
  for (size_t i = 0; i < smoothed.size(); ++i) scale_of[height_.estimates()[i].frame] = smoothed[i];
  // The scale of each step i-1 -> i: that of the first keyframe at or after frame i (the last
  // final keyframe's for frames after it).
  std::vector<double> step(poses.size(), scale_of.empty() ? 1.0 : scale_of.rbegin()->second);
  double next = step.back();
  for (size_t i = poses.size(); i-- > 0;) {
    if (records_[i].anchor == i) {
      const auto it = scale_of.find(i);
      if (it != scale_of.end()) next = it->second;
    }
    step[i] = next;
  }
  std::vector<Pose> out(poses.size());
  out[0] = poses[0];
  for (size_t i = 1; i < poses.size(); ++i) {
    out[i] = out[i - 1] * ScaledStep(InverseRigid(poses[i - 1]) * poses[i], step[i]);
  }
  return out;
}

std::vector<KeyframeDepth> Odometry::WindowDepths() {
  JoinRefine();
  std::vector<KeyframeDepth> out;
  for (const auto& e : window_) out.push_back({e.frame, e.data.depth_m, e.data.uncertainty_m});
  return out;
}

std::string Odometry::SaveState() {
  JoinRefine();
  json j;
  j["format"] = "devo-odometry-state-3";
  json frames = json::array();
  for (const auto& r : records_) {
    frames.push_back({{"anchor", r.anchor},
                      {"anchor_from_frame", PoseJson(r.anchor_from_frame)},
                      {"net_anchor_from_frame", PoseJson(r.net_anchor_from_frame)},
                      {"made_from_previous", PoseJson(r.made_from_previous)},
                      {"net_log_exposure", r.net_log_exposure},
                      {"raw", PoseJson(r.raw_world_from_cam)},
                      {"skipped", r.skipped},
                      {"blank", r.blank},
                      {"held", r.held}});
  }
  j["frames"] = frames;
  json kfs = json::array();
  for (const auto& [frame, k] : keyframes_) {
    kfs.push_back({{"frame", frame}, {"pose", PoseJson(k.world_from_cam)}, {"a", k.a}, {"b", k.b}});
  }
  j["keyframes"] = kfs;
  json win = json::array();
  for (const auto& e : window_) {
    json rho = json::array();
    for (const auto& p : e.data.data->points) rho.push_back(p.rho);
    win.push_back({{"frame", e.frame},
                   {"prior", PoseJson(e.data.prior_prev_from_this)},
                   {"has_prior", e.data.has_prior},
                   {"rho", rho}});
  }
  j["window"] = win;
  json prior = {{"frames", prior_.frames},
                {"rows", prior_.jacobian.rows()},
                {"cols", prior_.jacobian.cols()}};
  prior["x0"] = prior_.x0;
  prior["J"] =
      std::vector<double>(prior_.jacobian.data(), prior_.jacobian.data() + prior_.jacobian.size());
  prior["r0"] = std::vector<double>(prior_.r0.data(), prior_.r0.data() + prior_.r0.size());
  j["marginal_prior"] = prior;
  j["prev_a"] = prev_a_;
  j["prev_b"] = prev_b_;
  j["next_is_keyframe"] = next_is_keyframe_;
  j["first_rmse"] = first_rmse_;
  j["tracking"] = {
      {"tracked", tracking_.tracked},           {"failed", tracking_.failed},
      {"search_moved", tracking_.search_moved}, {"gap_starts", tracking_.gap_starts},
      {"rmse_sum", tracking_.rmse_sum},         {"failed_frames", tracking_.failed_frames}};
  j["epipolar"] = {{"searched", epipolar_.searched},
                   {"moved", epipolar_.moved},
                   {"ambiguous", epipolar_.ambiguous}};
  j["times"] = {{"depth_ms", times_.depth_ms},           {"pose_ms", times_.pose_ms},
                {"refine_ms", times_.refine_ms},         {"map_ms", times_.map_ms},
                {"track_ms", times_.track_ms},           {"depth_calls", times_.depth_calls},
                {"pose_calls", times_.pose_calls},       {"refine_calls", times_.refine_calls},
                {"map_calls", times_.map_calls},         {"track_calls", times_.track_calls},
                {"refine_cpu_ms", times_.refine_cpu_ms}, {"track_cpu_ms", times_.track_cpu_ms}};
  json sums = json::array();
  for (const auto& s : summaries_) {
    sums.push_back({{"initial_cost", s.initial_cost},
                    {"final_cost", s.final_cost},
                    {"iterations", s.iterations},
                    {"usable", s.usable},
                    {"points", s.points},
                    {"marginalized", s.marginalized}});
  }
  j["refine_summaries"] = sums;
  json heights = json::array();
  for (const auto& h : height_.estimates()) {
    heights.push_back({{"frame", h.frame},
                       {"found", h.found},
                       {"fitted_height_m", h.fitted_height_m},
                       {"tilt_deg", h.tilt_deg},
                       {"inliers", h.inliers},
                       {"points", h.points},
                       {"ratio", h.ratio},
                       {"applied", h.applied},
                       {"reason", h.reason},
                       {"source", h.source}});
  }
  j["camera_height"] = heights;
  j["last_final"] = PoseJson(last_final_);
  j["last_final_scaled"] = PoseJson(last_final_scaled_);
  return j.dump();
}

void Odometry::RestoreState(const std::string& text,
                            const std::function<FrameInput(size_t)>& load) {
  const json j = json::parse(text);
  if (j.at("format").get<std::string>() != "devo-odometry-state-3") {
    throw IoError("state.json", 0,
                  "not a devo odometry state of this version (states of the previous backend "
                  "cannot be resumed: run again without --resume)");
  }
  records_.clear();
  for (const auto& f : j.at("frames")) {
    FrameRecord r;
    r.anchor = f.at("anchor").get<size_t>();
    r.anchor_from_frame = PoseFromJson(f.at("anchor_from_frame"));
    r.net_anchor_from_frame = PoseFromJson(f.at("net_anchor_from_frame"));
    r.made_from_previous = PoseFromJson(f.at("made_from_previous"));
    r.net_log_exposure = f.at("net_log_exposure").get<double>();
    r.raw_world_from_cam = PoseFromJson(f.at("raw"));
    r.skipped = f.at("skipped").get<bool>();
    r.blank = f.value("blank", false);  // absent in states of runs before blank frames
    r.held = f.value("held", false);    // ... and static ones
    records_.push_back(r);
  }
  keyframes_.clear();
  for (const auto& k : j.at("keyframes")) {
    keyframes_[k.at("frame").get<size_t>()] = {PoseFromJson(k.at("pose")), k.at("a").get<double>(),
                                               k.at("b").get<double>()};
  }
  std::vector<HeightEstimate> heights;
  for (const auto& h : j.at("camera_height")) {
    HeightEstimate e;
    e.frame = h.at("frame").get<size_t>();
    e.found = h.at("found").get<bool>();
    e.fitted_height_m = h.at("fitted_height_m").get<double>();
    e.tilt_deg = h.at("tilt_deg").get<double>();
    e.inliers = h.at("inliers").get<int>();
    e.points = h.at("points").get<int>();
    e.ratio = h.at("ratio").get<double>();
    e.applied = h.at("applied").get<double>();
    e.reason = h.at("reason").get<std::string>();
    e.source = h.value("source", "points");  // absent in states from before the alignment
    heights.push_back(e);
  }
  height_.Restore(std::move(heights));
  last_final_ = PoseFromJson(j.at("last_final"));
  last_final_scaled_ = PoseFromJson(j.at("last_final_scaled"));
  window_.clear();
  const json& t = j.at("times");
  const StageTimes saved_times{t.at("depth_ms").get<double>(), t.at("pose_ms").get<double>(),
                               t.at("refine_ms").get<double>(), t.at("map_ms").get<double>(),
                               t.at("track_ms").get<double>(), t.at("depth_calls").get<int>(),
                               t.at("pose_calls").get<int>(), t.at("refine_calls").get<int>(),
                               t.at("map_calls").get<int>(), t.at("track_calls").get<int>(),
                               // absent from the states of older builds
                               t.value("refine_cpu_ms", 0.0), t.value("track_cpu_ms", 0.0)};
  for (const auto& w : j.at("window")) {
    WindowEntry e;
    e.frame = w.at("frame").get<size_t>();
    PrepareKeyframeImages(load(e.frame), &e);
    const KeyframeState& k = keyframes_.at(e.frame);
    e.data.world_from_cam = k.world_from_cam;
    e.data.a = k.a;
    e.data.b = k.b;
    e.data.prior_prev_from_this = PoseFromJson(w.at("prior"));
    e.data.has_prior = w.at("has_prior").get<bool>();
    const auto rho = w.at("rho").get<std::vector<double>>();
    auto& points = e.data.data->points;
    if (rho.size() != points.size()) {
      throw IoError("state.json", 0,
                    fmt::format("keyframe {} has {} points again but the state holds {}: the "
                                "sequence or the model changed since the state was written",
                                e.frame, points.size(), rho.size()));
    }
    for (size_t i = 0; i < rho.size(); ++i) points[i].rho = rho[i];
    window_.push_back(std::move(e));
  }
  const json& p = j.at("marginal_prior");
  prior_ = MarginalPrior();
  prior_.frames = p.at("frames").get<std::vector<size_t>>();
  prior_.x0 = p.at("x0").get<std::vector<std::array<double, 9>>>();
  const auto rows = p.at("rows").get<Eigen::Index>(), cols = p.at("cols").get<Eigen::Index>();
  const auto jv = p.at("J").get<std::vector<double>>();
  const auto rv = p.at("r0").get<std::vector<double>>();
  prior_.jacobian = Eigen::Map<const Eigen::MatrixXd>(jv.data(), rows, cols);
  prior_.r0 = Eigen::Map<const Eigen::VectorXd>(rv.data(), static_cast<Eigen::Index>(rv.size()));
  times_ = saved_times;
  prev_a_ = j.at("prev_a").get<double>();
  prev_b_ = j.at("prev_b").get<double>();
  next_is_keyframe_ = j.at("next_is_keyframe").get<bool>();
  first_rmse_ = j.at("first_rmse").get<double>();
  epipolar_ = EpipolarStats();
  if (j.contains("epipolar")) {  // absent in states before the search
    const json& ep = j.at("epipolar");
    epipolar_.searched = ep.at("searched").get<int>();
    epipolar_.moved = ep.at("moved").get<int>();
    epipolar_.ambiguous = ep.at("ambiguous").get<int>();
  }
  const json& tr = j.at("tracking");
  tracking_ = TrackingStats();
  tracking_.tracked = tr.at("tracked").get<int>();
  tracking_.failed = tr.at("failed").get<int>();
  tracking_.search_moved = tr.at("search_moved").get<int>();
  tracking_.gap_starts = tr.value("gap_starts", 0);  // absent before skipped-frame guesses
  tracking_.rmse_sum = tr.at("rmse_sum").get<double>();
  tracking_.failed_frames = tr.at("failed_frames").get<std::vector<size_t>>();
  summaries_.clear();
  for (const auto& s : j.at("refine_summaries")) {
    RefineSummary r;
    r.initial_cost = s.at("initial_cost").get<double>();
    r.final_cost = s.at("final_cost").get<double>();
    r.iterations = s.at("iterations").get<int>();
    r.usable = s.at("usable").get<bool>();
    r.points = s.at("points").get<int>();
    r.marginalized = s.at("marginalized").get<bool>();
    summaries_.push_back(r);
  }
  // The next frame is predicted from the last frame given to the networks (not a skipped or a
  // static one).
  for (size_t i = records_.size(); i-- > 0;) {
    if (!records_[i].skipped && !records_[i].held) {
      prev_bgr_ = load(i).bgr;
      break;
    }
  }
}

}  // namespace devo
