#include "app/run_pipeline.h"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/camera_height.h"
#include "app/eval_command.h"
#include "app/map_settings.h"
#include "app/stop_signal.h"
#include "core/common/atomic_file.h"
#include "core/common/background_queue.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/progress.h"
#include "core/common/text_parse.h"
#include "core/config/config_reader.h"
#include "core/eval/evaluate.h"
#include "core/eval/plots.h"
#include "core/eval/report.h"
#include "core/io/image_io.h"
#include "core/io/kitti_odometry.h"
#include "core/io/trajectory_io.h"
#include "core/net/depth_pose_model.h"
#include "core/odometry/odometry.h"
#include "core/refine/window_refiner.h"
#include "core/train/online_adapter.h"
#include "mapping/background_fusion.h"
#include "mapping/map_builder.h"

namespace devo::app {
namespace fs = std::filesystem;

namespace {

// The process's resident memory (VmRSS) or its peak so far (VmHWM) in MB; 0 where
// /proc/self/status does not exist.
double ProcMemoryMb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size())) / 1024.0;  // kB
  }
  return 0.0;
}

}  // namespace
using nlohmann::json;
namespace {

Trajectory MakeTrajectory(const std::vector<Pose>& poses, const KittiOdometrySequence& seq) {
  Trajectory t;
  t.world_from_cam = poses;
  for (size_t i = 0; i < poses.size(); ++i) {
    t.frame_indices.push_back(static_cast<int64_t>(i));
    if (i < seq.timestamps_s().size()) t.timestamps_s.push_back(seq.timestamps_s()[i]);
  }
  if (t.timestamps_s.size() != poses.size()) t.timestamps_s.clear();
  return t;
}

MapKeyframe ToMapKeyframe(const FinalKeyframe& k) {
  MapKeyframe m;
  m.world_from_cam = k.world_from_cam;
  m.bgr = k.bgr;
  m.depth_m = k.depth_m;
  m.uncertainty_m = k.uncertainty_m;
  m.camera = k.camera;
  return m;
}

// A pose from the 12 row-major numbers of a JSON array.
Pose PoseOf(const json& a) {
  Pose p = Pose::Identity();
  size_t i = 0;
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index c = 0; c < 4; ++c) p(r, c) = a.at(i++).get<double>();
  }
  return p;
}

std::string KeyframeName(size_t frame) { return fmt::format("{:06d}", frame); }

json HeightJson(const HeightEstimate& h) {
  json j{{"frame", h.frame}, {"found", h.found}, {"applied", h.applied}};
  if (h.found) {
    j["source"] = h.source;
    j["fitted_height_m"] = h.fitted_height_m;
    j["ratio"] = h.ratio;
    j["inliers"] = h.inliers;
    j["points"] = h.points;
    j["tilt_deg"] = h.tilt_deg;
  } else {
    j["reason"] = h.reason;
  }
  return j;
}

void SaveKeyframe(const fs::path& dir, const FinalKeyframe& k) {
  fs::create_directories(dir);
  WriteImage(dir / (KeyframeName(k.frame) + ".png"), k.bgr);
  WriteDepthPng(dir / (KeyframeName(k.frame) + "_depth.png"), k.depth_m);
  if (!k.uncertainty_m.empty()) {
    WriteDepthPng(dir / (KeyframeName(k.frame) + "_sigma.png"), k.uncertainty_m);
  }
}

}  // namespace

RunResult RunPipeline(const RunArgs& args) {
  // Everything that can be refused is checked before the output folder is touched.
  RunConfig config;
  if (args.overrides_set) {
    config = args.overrides;
  } else {
    ConfigReader reader;
    if (!args.config.empty()) reader = ConfigReader::FromFile(args.config);
    config = ReadRunConfig(reader);
  }
  if (!args.adapt.empty()) config.adapt.mode = args.adapt;
  DepthPoseModel model = DepthPoseModel::Load(args.model, {InferenceThreads(config)});
  std::string scale_source = model.spec().metres_per_unit > 0
                                 ? model.spec().scale_source
                                 : "none: the model folder has no metres_per_unit (network units)";
  if (config.network_scale > 0) {
    log::Info(fmt::format("network_scale {} from the config overrides the model's {}",
                          config.network_scale, model.metres_per_unit()));
    model.OverrideMetresPerUnit(config.network_scale);
    scale_source = "the run config's network_scale (overrides the model's)";
  }
  const KittiOdometrySequence seq = KittiOdometrySequence::Open(args.sequence, args.seq);
  if (!args.camera_height.empty()) {
    config.camera_height.height_m = ResolveCameraHeight(args.camera_height, seq.sequence_dir());
  }
  fs::path gt_path = args.gt;
  Trajectory gt;
  if (!gt_path.empty()) gt = ReadTrajectory(gt_path);
  const fs::path depth_dir = seq.sequence_dir() / "depth_2";
  if (config.oracle_depth && !fs::is_directory(depth_dir)) {
    throw IoError(depth_dir, 0,
                  "oracle_depth needs the ground-truth depth of a synthetic sequence");
  }
  const size_t total =
      args.max_frames > 0 ? std::min(seq.size(), static_cast<size_t>(args.max_frames)) : seq.size();
  if (total < 2) throw IoError(seq.sequence_dir(), 0, "needs at least two frames");
  if (args.on_bad_frame != "stop" && args.on_bad_frame != "skip") {
    throw ConfigError("--on-bad-frame", 0, "must be stop or skip");
  }

  const bool adapt_online = config.adapt.mode == "online";
  if (adapt_online && config.oracle_depth) {
    throw ConfigError("adapt.mode", 0,
                      "online adaptation needs the network's depth, not oracle_depth");
  }
  const fs::path out = args.out;
  const fs::path state_path = out / "state.json";
  if (!args.resume && fs::exists(state_path)) {
    throw ConfigError(out, 0,
                      "holds a run already: pass --resume to continue it, or choose "
                      "another --out");
  }
  json saved_state;  // the state a resumed run continues from (null when fresh)
  if (args.resume && fs::exists(state_path)) {
    saved_state = json::parse(ReadTextFile(state_path));
    // Refused before anything in OUT is written (its config.yaml is the stopped run's).
    if (adapt_online != saved_state.contains("adapt")) {
      throw ConfigError(out, 0,
                        adapt_online
                            ? "was run without online adaptation: resume it without "
                              "--adapt online"
                            : "was run with online adaptation: resume it with --adapt online");
    }
  }
  fs::create_directories(out);
  if (!saved_state.is_null()) {
    // A run killed in the middle of a write leaves that write's temporary file (its target
    // is whole): the resumed run does not leave them lying about.
    if (const size_t n = RemoveStaleTemporaries(out); n > 0) {
      log::Info(
          fmt::format("removed {} temporary file(s) a stopped run left in {}", n, out.string()));
    }
  }
  ConfigWriter writer;
  WriteRunConfig(config, &writer);
  WriteFileAtomically(out / "config.yaml", writer.Yaml());

  // With online adaptation the weights change as the run goes: a resumed run takes its window
  // keyframes' depth from the state (as the network gave it then), not from today's weights.
  const fs::path adapt_dir = out / "adapt";
  const fs::path adapt_depth_dir = adapt_dir / "keyframes";
  // Only the window's keyframes have their depth in the state: the restore also reloads the
  // last frame given to the networks, for its image alone, and that frame is not always one.
  std::set<size_t> saved_window;
  auto load = [&](size_t i) {
    FrameInput in;
    in.index = i;
    in.bgr = seq.LoadImage(i);
    if (config.oracle_depth)
      in.oracle_depth_m = ReadDepthPng(depth_dir / fmt::format("{:06d}.png", i));
    if (saved_window.count(i) != 0) {
      in.depth_m = ReadFloatTiff(adapt_depth_dir / (KeyframeName(i) + "_depth.tiff"));
      in.uncertainty_m = ReadFloatTiff(adapt_depth_dir / (KeyframeName(i) + "_sigma.tiff"));
    }
    return in;
  };

  Odometry odometry(config, &model, seq.camera(), MakeCeresRefiner(config.refine_options),
                    MakeCeresTracker(config.tracking));
  std::unique_ptr<train::OnlineAdapter> adapter;
  if (adapt_online) {
    adapter = std::make_unique<train::OnlineAdapter>(args.model, config.adapt, seq.camera(), &model,
                                                     total, adapt_dir);
  }
  std::unique_ptr<MapBuilder> map;
  const fs::path keyframe_dir = out / "keyframes";
  if (config.map.enabled) map = std::make_unique<MapBuilder>(ToMapSettings(config.map));
  // A final keyframe is fused on a thread of its own and its files are written on another:
  // the refinement's worker only hands it over, and the networks' thread, which bounds the
  // frame rate, does neither ray casting nor PNG compression (both fill the time the other
  // threads wait for each other).
  std::unique_ptr<BackgroundFusion> fusion;
  if (map) fusion = std::make_unique<BackgroundFusion>(map.get());
  // Final keyframes whose files are complete, in order, for the state (a resumed run re-fuses
  // them) and keyframes.txt: appended by file_writer's thread alone, read only after
  // file_writer.Wait() (which orders the appends before the read).
  std::vector<std::pair<size_t, Pose>> finals;
  if (!saved_state.is_null()) {
    for (const auto& k : saved_state.at("final_keyframes")) {
      finals.emplace_back(k.at("frame").get<size_t>(), PoseOf(k.at("pose")));
    }
  }
  BackgroundQueue file_writer;
  // On any way out, the worker's window ends before the fusion and the map it feeds go.
  const struct JoinWorker {
    Odometry* odometry;
    ~JoinWorker() {
      try {
        odometry->Sync();
      } catch (...) {  // the error that unwinds is the one to report
      }
    }
  } join_worker{&odometry};
  odometry.on_final_keyframe = [&](const FinalKeyframe& k) {
    if (fusion) fusion->Push(ToMapKeyframe(k));
    file_writer.Push([&, k] {  // the images are shared, not copied, and no longer change
      SaveKeyframe(keyframe_dir, k);
      finals.emplace_back(k.frame, k.world_from_cam);
    });
  };

  size_t first = 0;
  if (!saved_state.is_null()) {
    const json& j = saved_state;
    if (adapt_online) {
      for (const auto& w : j.at("odometry").at("window"))
        saved_window.insert(w.at("frame").get<size_t>());
    }
    odometry.RestoreState(j.at("odometry").dump(), load);
    saved_window.clear();
    if (adapter) {
      adapter->RestoreState(j.at("adapt").dump(), [&](size_t i) { return seq.LoadImage(i); });
    }
    first = odometry.frames();
    if (map) {
      // Re-fuse the keyframes that were final before the stop (their files are complete).
      for (const auto& k : j.at("final_keyframes")) {
        const size_t f = k.at("frame").get<size_t>();
        FinalKeyframe fk;
        fk.frame = f;
        fk.world_from_cam = PoseOf(k.at("pose"));
        fk.bgr = ReadColourImage(keyframe_dir / (KeyframeName(f) + ".png"));
        fk.depth_m = ReadDepthPng(keyframe_dir / (KeyframeName(f) + "_depth.png"));
        const fs::path sigma = keyframe_dir / (KeyframeName(f) + "_sigma.png");
        if (fs::exists(sigma)) fk.uncertainty_m = ReadDepthPng(sigma);
        fk.camera = odometry.work_camera();
        fusion->Push(ToMapKeyframe(fk));
      }
    }
    log::Info(fmt::format("resuming {} at frame {} of {}", out.string(), first, total));
  }
  auto save_state = [&] {
    json j;
    j["odometry"] = json::parse(odometry.SaveState());  // waits for the worker
    file_writer.Wait();  // the state lists only keyframes whose files are complete
    json f = json::array();
    for (const auto& [frame, pose] : finals) {
      json p = json::array();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) p.push_back(pose(r, c));
      f.push_back({{"frame", frame}, {"pose", p}});
    }
    j["final_keyframes"] = f;
    j["total_frames"] = total;
    std::vector<std::string> keep;  // the window's depth files
    if (adapter) {
      j["adapt"] = json::parse(adapter->SaveState());
      // The window's depth, exactly (a keyframe's never changes once made): what a resume
      // cannot predict again with weights that have moved on.
      for (const auto& k : odometry.WindowDepths()) {
        const std::string name = KeyframeName(k.frame);
        keep.push_back(name + "_depth.tiff");
        keep.push_back(name + "_sigma.tiff");
        if (fs::exists(adapt_depth_dir / keep.back())) continue;
        fs::create_directories(adapt_depth_dir);
        WriteFloatTiff(adapt_depth_dir / (name + "_depth.tiff"), k.depth_m);
        WriteFloatTiff(adapt_depth_dir / keep.back(), k.uncertainty_m);
      }
    }
    WriteFileAtomically(state_path, j.dump() + "\n");
    if (adapter && fs::is_directory(adapt_depth_dir)) {
      for (const auto& e : fs::directory_iterator(adapt_depth_dir)) {
        if (std::find(keep.begin(), keep.end(), e.path().filename().string()) == keep.end()) {
          fs::remove(e.path());
        }
      }
    }
  };

  const auto start = std::chrono::steady_clock::now();
  // Resident memory as the run goes (every checkpoint_every frames), beside the map's share:
  // what the streaming itself holds is the difference.
  json memory_trace = json::array();
  auto trace_memory = [&](size_t frames) {
    if (fusion) fusion->Wait();  // the map is read here
    const double map_mb = map ? static_cast<double>(map->MemoryBytes()) / (1024.0 * 1024.0) : 0.0;
    memory_trace.push_back(
        {{"frames", frames}, {"rss_mb", ProcMemoryMb("VmRSS")}, {"map_mb", map_mb}});
  };
  // What a stop (signal) leaves beside the state: the trajectory so far and a partial summary.
  auto write_partial = [&](size_t done, const std::string& why) {
    const Trajectory refined = MakeTrajectory(odometry.RefinedPoses(), seq);
    WriteTrajectory(out / "trajectory.txt", refined, TrajectoryFormat::kKitti);
    WriteTrajectory(out / "raw_trajectory.txt", MakeTrajectory(odometry.RawPoses(), seq),
                    TrajectoryFormat::kKitti);
    const json partial{
        {"partial", true},
        {"stopped_by", why},
        {"frames_done", done},
        {"frames", total},
        {"resumed_from", first},
        {"skipped_frames", odometry.skipped_frames()},
        {"blank_frames", odometry.blank_frames()},
        {"static_frames", odometry.static_frames()},
        {"resume", "devo run ... --resume continues from frame " + std::to_string(done)}};
    WriteFileAtomically(out / "summary.json", partial.dump(2) + "\n");
  };
  InstallStopHandlers();
  {
    Progress progress("frames", total - first);
    for (size_t i = first; i < total; ++i) {
      FrameInput in;
      try {
        in = load(i);
      } catch (const InputError& e) {
        if (args.on_bad_frame != "skip") {
          // Nothing tracked so far is lost: --resume continues here once the file is fixed.
          save_state();
          log::Warn(
              fmt::format("frame {} cannot be read; the state of the {} frames before it "
                          "is saved: fix the file and run again with --resume, or pass "
                          "--on-bad-frame skip",
                          i, i));
          throw;
        }
        log::Warn(fmt::format("frame {} skipped ({}); its pose is interpolated", i, e.what()));
        odometry.SkipFrame(i);
        if (adapter) adapter->AfterFrame(i + 1);
        progress.Advance();
        continue;
      }
      odometry.Track(in);
      if (adapter) {
        // A blank frame or a camera standing still teaches nothing: only moving frames join.
        if (odometry.ShowsMotion(i)) adapter->AddFrame(i, in.bgr);
        adapter->AfterFrame(i + 1);
      }
      progress.Advance();
      if (const int sig = StopSignal(); sig != 0) {
        save_state();
        write_partial(i + 1, SignalName(sig));
        throw Stopped(sig, fmt::format("{}: stopped after frame {} of {}; state, trajectory so far "
                                       "and summary written to {} (--resume continues)",
                                       SignalName(sig), i + 1, total, out.string()));
      }
      if ((i + 1) % static_cast<size_t>(config.checkpoint_every) != 0) continue;
      odometry.Sync();  // the map may be growing on the refinement's worker
      trace_memory(i + 1);
      if (i + 1 < total) save_state();
    }
  }
  odometry.Finish();
  if (fusion) fusion->Wait();
  if (adapter) adapter->Wait();
  file_writer.Wait();
  const double peak_tracking_mb = ProcMemoryMb("VmHWM");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  RunResult result;
  result.frames = total;
  result.seconds = seconds;
  result.fps = seconds > 0 ? static_cast<double>(total - first) / seconds : 0;
  const Trajectory refined = MakeTrajectory(odometry.RefinedPoses(), seq);
  const Trajectory raw = MakeTrajectory(odometry.RawPoses(), seq);
  WriteTrajectory(out / "trajectory.txt", refined, TrajectoryFormat::kKitti);
  WriteTrajectory(out / "raw_trajectory.txt", raw, TrajectoryFormat::kKitti);
  if (!refined.timestamps_s.empty()) {
    WriteTrajectory(out / "trajectory_tum.txt", refined, TrajectoryFormat::kTum);
  }
  {
    std::string text = fmt::format("# frame fx fy cx cy width height: {} {} {} {} {} {}\n",
                                   odometry.work_camera().fx, odometry.work_camera().fy,
                                   odometry.work_camera().cx, odometry.work_camera().cy,
                                   odometry.work_camera().width, odometry.work_camera().height);
    for (const auto& [frame, pose] : finals) {
      text += fmt::format("{}", frame);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) text += fmt::format(" {:.9e}", pose(r, c));
      text += "\n";
    }
    WriteFileAtomically(keyframe_dir / "keyframes.txt", text);
  }
  json map_json = nullptr;
  if (map) {
    const MapStats stats =
        map->Save(out / "map.bt", out / "map.ot", out / "cloud.pcd", out / "cloud.ply");
    const MapFilterCounts& fc = stats.filters;
    map_json = {{"occupied_voxels", stats.occupied_voxels},
                {"nodes", stats.nodes},
                {"points_inserted", stats.points_inserted},
                {"cloud_points", stats.cloud_points},
                {"resolution_m", stats.resolution_m},
                {"memory_bytes", stats.memory_bytes},
                {"pixels",
                 {{"sampled", fc.sampled},
                  {"no_depth", fc.invalid},
                  {"removed_by_min_depth_m", fc.below_min_depth},
                  {"removed_by_max_relative_uncertainty", fc.too_uncertain},
                  {"beyond_max_range_m", fc.beyond_max_range}}}};
    // A filter that removed everything there was is a setting that does not fit the data.
    const size_t with_depth = fc.sampled - fc.invalid;
    if (fc.sampled > 0 && stats.points_inserted == 0) {
      const char* key = fc.below_min_depth >= fc.too_uncertain ? "map.min_depth_m"
                                                               : "map.max_relative_uncertainty";
      log::Warn(fmt::format(
          "the map is empty: {} removed {} of the {} pixels with depth (check the key, and the "
          "model's scale: {})",
          with_depth == 0 ? "no depth at all;" : key,
          std::max(fc.below_min_depth, fc.too_uncertain), with_depth, scale_source));
    }
  }

  if (!gt_path.empty()) {
    EvalOptions eo;
    eo.align = AlignMode::kSim3;
    const Trajectory gt_cut = [&] {
      Trajectory g = gt;
      if (g.world_from_cam.size() > total) {
        g.world_from_cam.resize(total);
        if (!g.timestamps_s.empty()) g.timestamps_s.resize(total);
        if (!g.frame_indices.empty()) g.frame_indices.resize(total);
      }
      return g;
    }();
    const double path = gt_cut.PathLength();
    if (path < 800) {
      // Short sequence: the devkit's 100-800 m segments do not fit; use lengths that do,
      // labelled non-standard in the report.
      eo.kitti.lengths_m.clear();
      const double step = std::max(1.0, std::floor(path / 8.0));
      for (int i = 1; i <= 4; ++i) eo.kitti.lengths_m.push_back(step * i);
    }
    const SequenceEvaluation er = EvaluateSequence(gt_cut, refined, eo, "refined");
    const SequenceEvaluation ew = EvaluateSequence(gt_cut, raw, eo, "raw");
    WriteFileAtomically(out / "eval.json", SequenceReportJson(er));
    WriteFileAtomically(out / "eval_raw.json", SequenceReportJson(ew));
    WriteFileAtomically(out / "eval.txt", SequenceReportText(er));
    WriteFileAtomically(out / "eval_raw.txt", SequenceReportText(ew));
    WriteEvaluationPlots(out / "plots", er);
    result.evaluated = true;
    result.ate_refined_m = er.ate.rmse;
    result.ate_raw_m = ew.ate.rmse;
    result.rpe_t_refined_m = er.rpe_translation.rmse;
    result.rpe_t_raw_m = ew.rpe_translation.rmse;
    result.rpe_r_refined_deg = er.rpe_rotation.rmse;
    result.rpe_r_raw_deg = ew.rpe_rotation.rmse;
  }

  const StageTimes& t = odometry.times();
  const double fused_ms = fusion ? fusion->fused_ms() : 0.0;  // the map thread's own time
  auto per = [](double ms, int n) { return n > 0 ? ms / n : 0.0; };
  int usable = 0, marginalized = 0;
  for (const auto& s : odometry.refine_summaries()) {
    usable += s.usable ? 1 : 0;
    marginalized += s.marginalized ? 1 : 0;
  }
  const TrackingStats& tracking = odometry.tracking();
  json summary{{"frames", total},
               {"fps", result.fps},
               {"seconds", seconds},
               {"resumed_from", first},
               {"stage_ms",
                {{"depth", per(t.depth_ms, t.depth_calls)},
                 {"pose", per(t.pose_ms, t.pose_calls)},
                 {"track", per(t.track_ms, t.track_calls)},
                 {"refine", per(t.refine_ms, t.refine_calls)},
                 {"map", per(t.map_ms + fused_ms, t.map_calls)}}},
               {"stage_cpu_ms",  // the threads' CPU time: the cost apart from waits for a core
                {{"track", per(t.track_cpu_ms, t.track_calls)},
                 {"refine", per(t.refine_cpu_ms, t.refine_calls)}}},
               {"stage_calls",
                {{"depth", t.depth_calls},
                 {"pose", t.pose_calls},
                 {"track", t.track_calls},
                 {"refine", t.refine_calls},
                 {"map", t.map_calls}}},
               {"refine",
                {{"windows", odometry.refine_summaries().size()},
                 {"usable", usable},
                 {"marginalized", marginalized},
                 {"epipolar_searched", odometry.epipolar().searched},
                 {"epipolar_moved", odometry.epipolar().moved}}},
               {"tracking",
                {{"tracked", tracking.tracked},
                 {"failed", tracking.failed},
                 {"failed_frames", tracking.failed_frames},
                 {"search_moved", tracking.search_moved},
                 {"gap_starts", tracking.gap_starts},
                 {"mean_rmse", tracking.tracked > 0 ? tracking.rmse_sum / tracking.tracked : 0.0}}},
               {"keyframes", finals.size()},
               {"partial", false},
               {"skipped_frames", odometry.skipped_frames()},
               {"blank_frames", odometry.blank_frames()},
               {"static_frames", odometry.static_frames()},
               {"memory",
                {{"peak_rss_tracking_mb", peak_tracking_mb},
                 {"peak_rss_mb", ProcMemoryMb("VmHWM")},
                 {"trace", memory_trace}}},
               {"model", args.model.string()},
               {"scale", {{"metres_per_unit", model.metres_per_unit()}, {"source", scale_source}}},
               {"sequence", seq.sequence_dir().string()},
               {"map", map_json}};
  if (config.camera_height.height_m > 0) {
    json per = json::array();
    int found = 0, aligned = 0;
    for (const auto& h : odometry.height_estimates()) {
      per.push_back(HeightJson(h));
      found += h.found ? 1 : 0;
      aligned += h.found && h.source == "alignment" ? 1 : 0;
    }
    const auto& est = odometry.height_estimates();
    summary["camera_height"] = {{"height_m", config.camera_height.height_m},
                                {"window", config.camera_height.window},
                                {"keyframes", est.size()},
                                {"keyframes_with_plane", found},
                                {"keyframes_aligned", aligned},
                                {"road_alignment", config.camera_height.road_alignment},
                                {"final_scale", est.empty() ? 1.0 : est.back().applied},
                                {"keyframes_detail", per}};
    if (found == 0) {
      log::Warn(
          fmt::format("--camera-height {}: no road plane was found in any keyframe, so the "
                      "trajectory keeps the model's scale ({})",
                      config.camera_height.height_m, scale_source));
    }
  }
  if (adapter) {
    const train::OnlineAdaptStats st = adapter->stats();
    const OnlineAdaptOptions& a = config.adapt;
    summary["adapt"] = {
        {"mode", a.mode},
        {"every_frames", a.every_frames},
        {"steps_per_update", a.steps},
        {"batch_size", a.batch_size},
        {"parts", a.parts},
        {"updates", st.updates},
        {"swaps", st.swaps},
        {"steps", st.steps},
        {"worker_seconds", st.worker_seconds},
        {"wait_seconds", st.wait_seconds},
        // null when no update ran (no swap frame before the end would have taken one)
        {"loss_first_update", st.losses.empty() ? json() : json(st.losses.front())},
        {"loss_last_update", st.losses.empty() ? json() : json(st.losses.back())},
        {"scale_change", st.scale_change},
        {"protocol",
         "online adaptation: the networks learned this sequence's frames while running (no "
         "ground truth); report these figures apart from the paper's protocol (trained on other "
         "sequences, tested unseen)"}};
  }
  if (result.evaluated) {
    summary["eval"] = {
        {"ate_rmse_m", {{"refined", result.ate_refined_m}, {"raw", result.ate_raw_m}}},
        {"rpe_trans_rmse_m", {{"refined", result.rpe_t_refined_m}, {"raw", result.rpe_t_raw_m}}},
        {"rpe_rot_rmse_deg",
         {{"refined", result.rpe_r_refined_deg}, {"raw", result.rpe_r_raw_deg}}}};
  }
  WriteFileAtomically(out / "summary.json", summary.dump(2) + "\n");
  save_state();
  return result;
}

}  // namespace devo::app
