// The per-frame tracker of `devo run`: DevNet pose for every frame, each frame then tracked
// directly against the newest keyframe (FrameTracker, started from the network's motion; the
// network's motion where tracking fails), keyframes chosen by the flow of the points
// (keyframe_policy.h) and given DevNet depth, a sliding window of the last N keyframes refined
// by a WindowRefiner with the leaving keyframe marginalised into a prior, and poses for every
// frame (each anchored to its keyframe, so later refinement moves it along).
// Frames are streamed: only the window's keyframes hold images. With `overlap` the window's
// refinement runs on a worker thread while the next frame goes through DevNet (the network
// needs nothing the refinement changes; everything that does waits for it), so the results are
// the same as one after the other. The state (everything but
// the window's images and depths, which are recomputed from the sequence) serialises to JSON
// for --resume.
#pragma once

#include <functional>
#include <future>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/config/run_config.h"
#include "core/geometry/pinhole_camera.h"
#include "core/geometry/trajectory.h"
#include "core/net/depth_pose_model.h"
#include "core/odometry/camera_height_scale.h"
#include "core/refine/epipolar_search.h"
#include "core/refine/frame_tracker.h"
#include "core/refine/window_refiner.h"

namespace devo {

struct FrameInput {
  size_t index = 0;
  cv::Mat bgr;             ///< CV_8UC3 at the sequence's size
  cv::Mat oracle_depth_m;  ///< ground-truth depth (oracle mode), else empty
  /// A keyframe's depth and uncertainty at the working size as the network gave them before
  /// (a resumed run whose weights changed since: online adaptation), else empty.
  cv::Mat depth_m, uncertainty_m;
};

/// The depth a window keyframe was made with (WindowDepths), for a resume that cannot predict
/// it again.
struct KeyframeDepth {
  size_t frame = 0;
  cv::Mat depth_m, uncertainty_m;  ///< at the working size
};

/// A keyframe whose pose will not change any more (it left the window, or the run ended).
struct FinalKeyframe {
  size_t frame = 0;
  Pose world_from_cam;
  cv::Mat bgr;            ///< at the working size
  cv::Mat depth_m;        ///< at the working size
  cv::Mat uncertainty_m;  ///< at the working size (empty for oracle depth)
  PinholeCamera camera;   ///< at the working size
};

struct StageTimes {
  double depth_ms = 0, pose_ms = 0, refine_ms = 0, map_ms = 0, track_ms = 0;
  int depth_calls = 0, pose_calls = 0, refine_calls = 0, map_calls = 0, track_calls = 0;
  /// CPU time of the window solves and the tracking (their threads'): the wall times above
  /// include the waits for a core while the networks, the map and the file writer run.
  double refine_cpu_ms = 0, track_cpu_ms = 0;
};

/// What the frame tracker did over the run.
struct TrackingStats {
  int tracked = 0;       ///< frames tracked successfully
  int failed = 0;        ///< frames where tracking failed (the network's motion was kept)
  int search_moved = 0;  ///< frames whose start a rotation hypothesis replaced
  int gap_starts = 0;    ///< frames after skipped ones started from the constant-velocity guess
  double rmse_sum = 0;   ///< sum of the successful frames' rmse (grey levels)
  std::vector<size_t> failed_frames;
};

class Odometry {
 public:
  /// `model` may be null only in oracle mode with refinement (then the pose network is
  /// replaced by `oracle_motion`). `camera` is the sequence's, at its image size.
  Odometry(const RunConfig& config, const DepthPoseModel* model, const PinholeCamera& camera,
           std::unique_ptr<WindowRefiner> refiner, std::unique_ptr<FrameTracker> tracker);

  /// Processes the next frame (indices must follow each other). A blank frame after the first
  /// is recorded as skipped (blank_frames).
  void Track(const FrameInput& frame);
  /// Records frame `index` (the next) as unreadable: it gets the pose of the frames beside it
  /// (interpolated in RefinedPoses/RawPoses) and the next frame is predicted from the frame
  /// before it. Not for the first frame (throws IoError).
  void SkipFrame(size_t index);
  /// Frames recorded by SkipFrame.
  std::vector<size_t> skipped_frames() const;
  /// Frames Track found blank (grey levels flatter than RunConfig::min_frame_contrast) and
  /// skipped the same way: the networks are not asked about a frame that shows nothing.
  std::vector<size_t> blank_frames() const;
  /// Frames Track found to repeat the frame before (a camera standing still): each keeps the
  /// pose of the frame before it.
  std::vector<size_t> static_frames() const;
  /// Whether frame `index` was tracked from its own image (not unreadable, blank or static).
  bool ShowsMotion(size_t index) const;
  /// Ends the run: the window's keyframes become final.
  void Finish();
  /// Waits for the refinement (and the final-keyframe call) in flight, if any.
  void Sync() { JoinRefine(); }

  /// Called for each keyframe when it becomes final (mapping hooks in here); from the
  /// refinement's worker thread for the keyframe a window marginalises (after its solve, in
  /// keyframe order), so it must not touch what Track reads; Sync() waits for it.
  std::function<void(const FinalKeyframe&)> on_final_keyframe;

  size_t frames() const { return records_.size(); }
  /// world_from_cam of every frame so far: refined (anchored to refined keyframes) or raw.
  std::vector<Pose> RefinedPoses() const;
  std::vector<Pose> RawPoses() const;
  const std::vector<RefineSummary>& refine_summaries() const { return summaries_; }
  const TrackingStats& tracking() const { return tracking_; }
  /// The new keyframes' epipolar depth searches, summed (refine.epipolar_search).
  const EpipolarStats& epipolar() const { return epipolar_; }
  /// The camera-height scale's estimates, one per final keyframe (empty when it is off). With
  /// it on, the camera height is an output correction: the backend runs in the model's scale;
  /// each keyframe, when final, gets a scale from the road plane of its refined points
  /// (running median), and the poses given out (on_final_keyframe, RefinedPoses, RawPoses) and
  /// the final keyframes' depth are scaled along the trajectory by it.
  const std::vector<HeightEstimate>& height_estimates() const { return height_.estimates(); }
  StageTimes& times() { return times_; }
  const StageTimes& times() const { return times_; }
  const PinholeCamera& work_camera() const { return work_camera_; }

  /// The window's keyframes' depth (waits for a refinement in flight).
  std::vector<KeyframeDepth> WindowDepths();
  /// JSON of the state after the last tracked frame (waits for a refinement in flight).
  std::string SaveState();
  /// Restores a state written by SaveState; `load` gives the frames the window needs again.
  void RestoreState(const std::string& json, const std::function<FrameInput(size_t)>& load);

 private:
  struct FrameRecord {
    size_t anchor = 0;                              ///< frame index of the keyframe it hangs on
    Pose anchor_from_frame = Pose::Identity();      ///< tracked (or the network's where it failed)
    Pose net_anchor_from_frame = Pose::Identity();  ///< the pose network's chain from the anchor
    /// For a keyframe: its tracked pose relative to the keyframe before it when it was made.
    Pose made_from_previous = Pose::Identity();
    double net_log_exposure = 0;  ///< log(a_frame / a_anchor) by the pose network's brightness
    Pose raw_world_from_cam = Pose::Identity();
    bool skipped = false;  ///< unreadable (SkipFrame) or blank: its pose from its neighbours
    bool blank = false;    ///< skipped because it was blank (RunConfig::min_frame_contrast)
    bool held = false;     ///< static (RunConfig::static_frame_difference): the pose before
  };
  struct KeyframeState {
    Pose world_from_cam = Pose::Identity();
    double a = 1, b = 0;
  };
  struct WindowEntry {
    size_t frame = 0;
    RefineFrame data;
    cv::Mat bgr;
  };

  cv::Mat ToWork(const cv::Mat& bgr) const;
  /// Depth, points and pyramid of a keyframe.
  void PrepareKeyframeImages(const FrameInput& in, WindowEntry* entry);
  struct RefineDone {
    RefineSummary summary;
    double ms = 0;
    double cpu_ms = 0;  ///< the worker's CPU time in the solve
    double map_ms = 0;  ///< the leaving keyframe's on_final_keyframe, run by the worker
    bool finalised = false;
  };
  /// Refines the window on a worker thread (joined by JoinRefine).
  void StartRefine();
  /// Waits for the refinement in flight, if any, and takes its result.
  void JoinRefine();
  void FinaliseFront();
  /// on_final_keyframe for window entry `e` at `world_from_cam` with exposure (a, b); `next`,
  /// the keyframe after it at its state (null for the last), serves the road alignment of the
  /// camera height. Its time in ms.
  double EmitFinal(const WindowEntry& e, const Pose& world_from_cam, double a, double b,
                   const RefineFrame* next);
  /// Tracks the frame against the newest keyframe (its pyramid given, or built when null);
  /// true when it succeeded.
  /// Whether `bgr` repeats the last frame given to the networks (static_frame_difference).
  bool IsStatic(const cv::Mat& bgr) const;
  /// Extra starting poses (anchor_from_frame) for tracking frame `index` when the frames
  /// before it were skipped: the last step read, carried across the gap.
  std::vector<Pose> GapGuesses(size_t index, const FrameRecord& rec) const;
  bool TrackFrame(const FrameInput& in, const std::vector<PyramidLevel>* pyramid, FrameRecord* rec,
                  double* a, double* b);

  RunConfig config_;
  const DepthPoseModel* model_;
  PinholeCamera camera_, work_camera_;
  std::unique_ptr<WindowRefiner> refiner_;
  std::unique_ptr<FrameTracker> tracker_;
  MarginalPrior prior_;            ///< what the keyframes that left the window left behind
  bool next_is_keyframe_ = false;  ///< the last tracking's error doubled
  double first_rmse_ = 0;          ///< rmse of the first frame tracked on the newest keyframe
  TrackingStats tracking_;
  EpipolarStats epipolar_;
  /// The window's points in the newest keyframe (tracking.window_points), built for the
  /// first frame tracked after the window changed (a keyframe entered, a refinement joined).
  std::shared_ptr<KeyframeData> reference_;
  CameraHeightScale height_;  ///< the scale of each final keyframe (camera height)
  Pose last_final_ = Pose::Identity(), last_final_scaled_ = Pose::Identity();
  /// Applies the keyframes' camera-height scales to `poses` (a chain over every frame): the
  /// steps into keyframe k and the frames before it since the previous keyframe take k's.
  std::vector<Pose> ScaledChain(const std::vector<Pose>& poses) const;
  /// Replaces the poses of skipped frames by the interpolation between the nearest frames
  /// that were read (the last one's where none follows).
  void InterpolateSkipped(std::vector<Pose>* poses) const;
  std::vector<FrameRecord> records_;
  std::map<size_t, KeyframeState> keyframes_;
  std::vector<WindowEntry> window_;
  cv::Mat prev_bgr_;
  double prev_a_ = 1, prev_b_ = 0;
  std::vector<RefineSummary> summaries_;
  StageTimes times_;
  RefineProblem pending_problem_;  ///< the problem in flight (the worker writes its result here)
  size_t pending_frame_ = 0;       ///< the keyframe whose window is in flight
  std::future<RefineDone> pending_;
};

}  // namespace devo
