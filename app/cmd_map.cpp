// `devo map`: re-fuse a finished run's keyframes into a map, or convert a map file.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <sstream>

#include "app/commands.h"
#include "app/map_settings.h"
#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "core/config/config_reader.h"
#include "core/config/run_config.h"
#include "core/io/image_io.h"
#include "mapping/map_builder.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

void Refuse(const fs::path& run, const fs::path& out, const fs::path& config_path) {
  const fs::path list = run / "keyframes" / "keyframes.txt";
  const auto lines = ReadTextLines(list);
  ConfigReader reader;
  if (!config_path.empty()) {
    reader = ConfigReader::FromFile(config_path);
  } else if (fs::exists(run / "config.yaml")) {
    reader = ConfigReader::FromFile(run / "config.yaml");
  }
  const RunConfig config = ReadRunConfig(reader);
  PinholeCamera cam;
  MapBuilder map(ToMapSettings(config.map));
  size_t inserted = 0;
  for (const auto& text_line : lines) {
    const std::string& line = text_line.text;
    const int number = text_line.number;
    if (line.rfind("# frame fx fy cx cy width height:", 0) == 0) {
      std::istringstream in(line.substr(line.find(':') + 1));
      if (!(in >> cam.fx >> cam.fy >> cam.cx >> cam.cy >> cam.width >> cam.height)) {
        throw IoError(list, number, "malformed camera line");
      }
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const std::vector<double> v = ParseNumbersExactly(line, 13, list, number);
    if (cam.width == 0) throw IoError(list, number, "camera line missing");
    MapKeyframe k;
    const auto frame = static_cast<int64_t>(v[0]);
    for (size_t r = 0; r < 3; ++r)
      for (size_t c = 0; c < 4; ++c) {
        k.world_from_cam(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            v[1 + r * 4 + c];
      }
    const std::string name = fmt::format("{:06d}", frame);
    const fs::path dir = run / "keyframes";
    k.bgr = ReadColourImage(dir / (name + ".png"));
    k.depth_m = ReadDepthPng(dir / (name + "_depth.png"));
    if (fs::exists(dir / (name + "_sigma.png")))
      k.uncertainty_m = ReadDepthPng(dir / (name + "_sigma.png"));
    if (k.depth_m.cols != cam.width || k.depth_m.rows != cam.height) {
      throw IoError(dir / (name + "_depth.png"), 0, "size differs from keyframes.txt's camera");
    }
    k.camera = cam;
    map.Insert(k);
    ++inserted;
  }
  if (inserted == 0) throw IoError(list, 0, "no keyframe listed");
  const std::string ext = out.extension().string();
  const MapStats st = map.Save(ext == ".bt" ? out : fs::path(), ext == ".ot" ? out : fs::path(),
                               ext == ".pcd" ? out : fs::path(), ext == ".ply" ? out : fs::path());
  std::printf("map: %zu keyframes fused, %zu occupied voxels at %.2f m, %zu cloud points -> %s\n",
              inserted, st.occupied_voxels, st.resolution_m, st.cloud_points, out.c_str());
}

}  // namespace

void RegisterMap(CLI::App& app) {
  auto in = std::make_shared<fs::path>();
  auto out = std::make_shared<fs::path>();
  auto config = std::make_shared<fs::path>();
  auto render = std::make_shared<fs::path>();
  CLI::App* cmd = app.add_subcommand(
      "map",
      "Fuse a finished run's keyframes into a map (.bt/.ot/.pcd/.ply), or convert a map "
      "file (an octree's occupied voxel centres become a cloud)");
  cmd->add_option("--in", *in, "A run folder (devo run --out) or a map file")->required();
  cmd->add_option("--out", *out, "Output map file: .bt, .ot, .pcd or .ply")->required();
  cmd->add_option("--config", *config, "Run config whose map.* keys to use (default: the run's)");
  cmd->add_option("--render", *render, "Also draw the written map as a PNG (a view from above)");
  cmd->callback([=] {
    const std::string ext = out->extension().string();
    if (ext != ".bt" && ext != ".ot" && ext != ".pcd" && ext != ".ply") {
      throw ConfigError(*out, 0, "unknown map format (expected .bt, .ot, .pcd or .ply)");
    }
    if (fs::is_directory(*in)) {
      Refuse(*in, *out, *config);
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
