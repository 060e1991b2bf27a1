// `devo map`: re-fuse a finished run's keyframes into a map, or convert a map file.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.h"
#include "app/map_settings.h"
#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/config/config_reader.h"
#include "core/config/run_config.h"
#include "core/eval/alignment.h"
#include "core/io/image_io.h"
#include "core/synth/synthetic_sequence.h"
#include "mapping/map_accuracy.h"
#include "mapping/map_builder.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

struct KeyframeEntry {
  int64_t frame = 0;
  Pose world_from_cam = Pose::Identity();
};

// keyframes.txt: the camera line, then "frame" and the 3x4 pose of each keyframe.
std::vector<KeyframeEntry> ReadKeyframeList(const fs::path& list, PinholeCamera* cam) {
  std::vector<KeyframeEntry> entries;
  for (const auto& text_line : ReadTextLines(list)) {
    const std::string& line = text_line.text;
    const int number = text_line.number;
    if (line.rfind("# frame fx fy cx cy width height:", 0) == 0) {
      std::istringstream in(line.substr(line.find(':') + 1));
      if (!(in >> cam->fx >> cam->fy >> cam->cx >> cam->cy >> cam->width >> cam->height)) {
        throw IoError(list, number, "malformed camera line");
      }
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const std::vector<double> v = ParseNumbersExactly(line, 13, list, number);
    if (cam->width == 0) throw IoError(list, number, "camera line missing");
    KeyframeEntry e;
    e.frame = static_cast<int64_t>(v[0]);
    for (size_t r = 0; r < 3; ++r)
      for (size_t c = 0; c < 4; ++c) {
        e.world_from_cam(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            v[1 + r * 4 + c];
      }
    entries.push_back(e);
  }
  if (entries.empty()) throw IoError(list, 0, "no keyframe listed");
  return entries;
}

// The run's keyframe poses aligned onto the generator's (Umeyama with scale, as `devo eval`
// aligns), so that the map is fused in the generator's world frame and metric units.
std::vector<Pose> AlignToTruth(const std::vector<KeyframeEntry>& entries,
                               const SyntheticSequence& truth, const fs::path& list, Sim3* align) {
  std::vector<Pose> est, gt;
  for (const KeyframeEntry& e : entries) {
    if (e.frame < 0 || static_cast<size_t>(e.frame) >= truth.size()) {
      throw IoError(
          list, 0, fmt::format("keyframe {} is not a frame of the ground-truth sequence", e.frame));
    }
    est.push_back(e.world_from_cam);
    gt.push_back(truth.WorldFromCam(static_cast<size_t>(e.frame)));
  }
  *align = ComputeAlignment(gt, est, AlignMode::kSim3);
  return ApplyAlignment(*align, est);
}

struct RefuseArgs {
  fs::path run, out, config, truth, json;
};

void Refuse(const RefuseArgs& args) {
  const fs::path list = args.run / "keyframes" / "keyframes.txt";
  ConfigReader reader;
  if (!args.config.empty()) {
    reader = ConfigReader::FromFile(args.config);
  } else if (fs::exists(args.run / "config.yaml")) {
    reader = ConfigReader::FromFile(args.run / "config.yaml");
  }
  const RunConfig config = ReadRunConfig(reader);
  PinholeCamera cam;
  const std::vector<KeyframeEntry> entries = ReadKeyframeList(list, &cam);
  std::unique_ptr<SyntheticSequence> truth;
  Sim3 align;
  std::vector<Pose> aligned;
  if (!args.truth.empty()) {
    truth = std::make_unique<SyntheticSequence>(ReadSynthOptions(args.truth / "synth.json"));
    aligned = AlignToTruth(entries, *truth, list, &align);
  }
  MapSettings settings = ToMapSettings(config.map);
  // Offline: every keyframe of the folder is fused (the run's map.min_spacing_m thins the
  // live map only, where fusion competes with tracking for the cores).
  settings.min_spacing_m = 0;
  MapBuilder map(settings);
  for (size_t i = 0; i < entries.size(); ++i) {
    const KeyframeEntry& e = entries[i];
    MapKeyframe k;
    const std::string name = fmt::format("{:06d}", e.frame);
    const fs::path dir = args.run / "keyframes";
    k.bgr = ReadColourImage(dir / (name + ".png"));
    k.depth_m = ReadDepthPng(dir / (name + "_depth.png"));
    if (fs::exists(dir / (name + "_sigma.png")))
      k.uncertainty_m = ReadDepthPng(dir / (name + "_sigma.png"));
    if (k.depth_m.cols != cam.width || k.depth_m.rows != cam.height) {
      throw IoError(dir / (name + "_depth.png"), 0, "size differs from keyframes.txt's camera");
    }
    k.camera = cam;
    k.world_from_cam = e.world_from_cam;
    if (truth) {
      // The aligned pose, and depths scaled by the alignment's scale.
      k.world_from_cam = aligned[i];
      k.depth_m.convertTo(k.depth_m, -1, align.scale);
      if (!k.uncertainty_m.empty()) k.uncertainty_m.convertTo(k.uncertainty_m, -1, align.scale);
    }
    map.Insert(k);
  }
  const std::string ext = args.out.extension().string();
  const fs::path& out = args.out;
  const MapStats st = map.Save(ext == ".bt" ? out : fs::path(), ext == ".ot" ? out : fs::path(),
                               ext == ".pcd" ? out : fs::path(), ext == ".ply" ? out : fs::path());
  std::printf("map: %zu keyframes fused, %zu occupied voxels at %.2f m, %zu cloud points -> %s\n",
              entries.size(), st.occupied_voxels, st.resolution_m, st.cloud_points, out.c_str());
  if (!truth) return;
  std::vector<size_t> frames;
  frames.reserve(entries.size());
  for (const KeyframeEntry& e : entries) frames.push_back(static_cast<size_t>(e.frame));
  const MapAccuracy acc =
      CompareVoxels(map.OccupiedCentres(),
                    TrueSurfaceVoxels(*truth, frames, settings.resolution_m, settings.min_depth_m,
                                      settings.max_range_m),
                    settings.resolution_m);
  std::printf(
      "map accuracy vs the generator's surfaces (sim3-aligned keyframes, scale %.4f; %.2f m "
      "voxels, one-voxel tolerance): precision %.3f, recall %.3f (%zu occupied, %zu true)\n",
      align.scale, settings.resolution_m, acc.precision, acc.recall, acc.occupied, acc.truth);
  if (!args.json.empty()) {
    nlohmann::json j;
    j["precision"] = acc.precision;
    j["recall"] = acc.recall;
    j["occupied_voxels"] = acc.occupied;
    j["true_voxels"] = acc.truth;
    j["resolution_m"] = settings.resolution_m;
    j["sim3_scale"] = align.scale;
    j["keyframes"] = entries.size();
    j["run"] = args.run.string();
    j["truth"] = args.truth.string();
    WriteFileAtomically(args.json, j.dump(2) + "\n");
  }
}

}  // namespace

void RegisterMap(CLI::App& app) {
  auto in = std::make_shared<fs::path>();
  auto out = std::make_shared<fs::path>();
  auto config = std::make_shared<fs::path>();
  auto render = std::make_shared<fs::path>();
  auto truth = std::make_shared<fs::path>();
  auto json = std::make_shared<fs::path>();
  CLI::App* cmd = app.add_subcommand(
      "map",
      "Fuse a finished run's keyframes (every one, whatever map.min_spacing_m) into a map "
      "(.bt/.ot/.pcd/.ply), or convert a map file (an octree's occupied voxel centres become a "
      "cloud)");
  cmd->add_option("--in", *in, "A run folder (devo run --out) or a map file")->required();
  cmd->add_option("--out", *out, "Output map file: .bt, .ot, .pcd or .ply")->required();
  cmd->add_option("--config", *config, "Run config whose map.* keys to use (default: the run's)");
  cmd->add_option("--render", *render, "Also draw the written map as a PNG (a view from above)");
  cmd->add_option("--truth", *truth,
                  "A devo synth sequence folder (with synth.json) the run was made on: fuse the "
                  "keyframes sim3-aligned to its ground truth and report the map's precision "
                  "and recall against the generator's exact surfaces");
  cmd->add_option("--json", *json, "With --truth: write the accuracy figures to this JSON file");
  cmd->callback([=] {
    const std::string ext = out->extension().string();
    if (ext != ".bt" && ext != ".ot" && ext != ".pcd" && ext != ".ply") {
      throw ConfigError(*out, 0, "unknown map format (expected .bt, .ot, .pcd or .ply)");
    }
    if (!truth->empty() && !fs::is_directory(*in)) {
      throw ConfigError(*in, 0, "--truth needs a run folder, not a map file");
    }
    if (fs::is_directory(*in)) {
      Refuse({*in, *out, *config, *truth, *json});
    } else {
      ConvertMapFile(*in, *out);
      const MapFileInfo info = ReadMapFile(*out);
      std::printf("map: wrote %s (%s, %zu %s)\n", out->c_str(), info.kind.c_str(),
                  info.kind == "octree" ? info.occupied : info.points,
                  info.kind == "octree" ? "occupied voxels" : "points");
    }
    if (!render->empty()) {
      RenderMapView(*out, *render);
      std::printf("map: drew %s\n", render->c_str());
    }
  });
}

}  // namespace devo::app
