#include "core/synth/synthetic_sequence.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/progress.h"
#include "core/common/text_parse.h"
#include "core/io/image_io.h"
#include "core/io/trajectory_io.h"
#include "core/synth/camera_path.h"
#include "core/synth/frame_faults.h"
#include "core/synth/look.h"
#include "core/synth/street_world.h"

namespace devo {
namespace {

using synth::CameraPath;
using synth::FaultKind;
using synth::StreetWorld;

void Validate(const SynthOptions& o) {
  auto bad = [](const char* key, const std::string& why) { throw ConfigError(key, 0, why); };
  if (o.frames < 1 || o.frames > 100000) bad("--frames", "must be 1..100000");
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192) {
    bad("--width/--height", "must be 16..8192 pixels");
  }
  if (o.supersample < 1 || o.supersample > 8) bad("--supersample", "must be 1..8");
  if (!(o.noise_sigma >= 0.0 && o.noise_sigma <= 0.5)) bad("--noise", "must be 0..0.5");
  if (o.moving_objects < 0 || o.moving_objects > 20) bad("--moving", "must be 0..20");
  if (o.sequence.empty() || o.sequence.find('/') != std::string::npos) {
    bad("--sequence", "must be a plain name such as 00");
  }
}

// KITTI raw 2011_09_26 rectified camera 2, scaled to the requested size (and its focal length
// by the look's factor).
PinholeCamera MakeCamera(int width, int height, double focal_scale) {
  const PinholeCamera kitti{721.5377, 721.5377, 609.5593, 172.854, 1242, 375};
  PinholeCamera c =
      width == kitti.width && height == kitti.height ? kitti : kitti.Resized(width, height);
  if (focal_scale != 1.0) {
    c.fx *= focal_scale;
    c.fy *= focal_scale;
  }
  return c;
}

// Smooth exposure changes: gain within ~[0.85, 1.15], bias within ~[-0.04, 0.04]; 1 and 0
// at frame 0.
struct Exposure {
  std::vector<double> gain, bias;
};

Exposure MakeExposure(const SynthOptions& o, const std::vector<synth::FrameFault>& faults) {
  Exposure e;
  std::mt19937_64 rng(o.seed * 0x2545F4914F6CDD1DULL + 5);
  std::uniform_real_distribution<double> period(25.0, 90.0), phase(0.0, 2 * M_PI);
  const double pg1 = period(rng), pg2 = period(rng), pb = period(rng);
  const double fg1 = phase(rng), fg2 = phase(rng), fb = phase(rng);
  for (int t = 0; t < o.frames; ++t) {
    if (!o.brightness_changes) {
      e.gain.push_back(1.0);
      e.bias.push_back(0.0);
      continue;
    }
    const double g = 0.09 * (std::sin(2 * M_PI * t / pg1 + fg1) - std::sin(fg1)) +
                     0.05 * (std::sin(2 * M_PI * t / pg2 + fg2) - std::sin(fg2));
    e.gain.push_back(std::exp(0.5 * g));
    e.bias.push_back(0.02 * (std::sin(2 * M_PI * t / pb + fb) - std::sin(fb)));
  }
  for (int t = 0; t < o.frames; ++t) {
    if (synth::HasFault(faults, FaultKind::kExposure, t)) {
      e.gain[static_cast<size_t>(t)] *= 2.0;
      e.bias[static_cast<size_t>(t)] *= 2.0;
    }
  }
  return e;
}

// The path frame each frame shows: a frozen frame shows the one before it (the camera stands).
std::vector<size_t> PathFrames(int frames, const std::vector<synth::FrameFault>& faults) {
  std::vector<size_t> out(static_cast<size_t>(frames), 0);
  for (int t = 1; t < frames; ++t) {
    out[static_cast<size_t>(t)] =
        out[static_cast<size_t>(t - 1)] + (synth::HasFault(faults, FaultKind::kFreeze, t) ? 0 : 1);
  }
  return out;
}

}  // namespace

struct SyntheticSequence::Impl {
  SynthOptions options;
  synth::Look look;
  std::vector<synth::FrameFault> faults;
  std::vector<size_t> path_frame;  ///< the path's frame seen at each frame (freezes repeat)
  PinholeCamera camera;
  CameraPath path;
  StreetWorld world;
  Exposure exposure;

  explicit Impl(const SynthOptions& o)
      : options(o),
        look(synth::LookByName(o.look)),
        faults(synth::ParseFrameFaults(o.faults, o.frames)),
        path_frame(PathFrames(o.frames, faults)),
        camera(MakeCamera(o.width, o.height, look.focal_scale)),
        // As long as without freezes, so that the world (built along it) is the same one.
        path(synth::PathOptions{o.frames, o.seed, o.stops, look.camera_height_m}),
        world(path, o.seed, o.moving_objects, look),
        exposure(MakeExposure(o, faults)) {}

  // The primitives near the camera of one frame, kept for the last frame asked for: Cast is
  // called once per pixel by checks and would otherwise rebuild the list every ray.
  std::shared_ptr<const StreetWorld::View> ViewOf(size_t frame) const {
    const std::lock_guard<std::mutex> lock(view_mutex);
    if (!view || view_frame != frame) {
      view = std::make_shared<const StreetWorld::View>(
          world.ViewAt(path.WorldFromCam(path_frame[frame]), frame));
      view_frame = frame;
    }
    return view;
  }
  mutable std::mutex view_mutex;
  mutable size_t view_frame = 0;
  mutable std::shared_ptr<const StreetWorld::View> view;

  Eigen::Vector3d RayDirection(const Pose& world_from_cam, double u, double v) const {
    // Unnormalised, with camera z = 1: the hit's ray parameter is its depth.
    return world_from_cam.topLeftCorner<3, 3>() *
           Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
  }
};

SynthOptions SynthPreset(const std::string& name) {
  SynthOptions o;
  if (name == "kitti") return o;
  if (name == "small") {
    o.width = 640;
    o.height = 192;
    return o;
  }
  throw ConfigError("--preset", 0, fmt::format("unknown preset '{}' (kitti, small)", name));
}

SyntheticSequence::SyntheticSequence(const SynthOptions& options) {
  Validate(options);
  impl_ = std::make_unique<Impl>(options);
}
SyntheticSequence::~SyntheticSequence() = default;
SyntheticSequence::SyntheticSequence(SyntheticSequence&&) noexcept = default;
SyntheticSequence& SyntheticSequence::operator=(SyntheticSequence&&) noexcept = default;

const SynthOptions& SyntheticSequence::options() const { return impl_->options; }
size_t SyntheticSequence::size() const { return impl_->path_frame.size(); }
const PinholeCamera& SyntheticSequence::camera() const { return impl_->camera; }
const Pose& SyntheticSequence::WorldFromCam(size_t frame) const {
  return impl_->path.WorldFromCam(impl_->path_frame.at(frame));
}
double SyntheticSequence::Gain(size_t frame) const { return impl_->exposure.gain.at(frame); }
double SyntheticSequence::Bias(size_t frame) const { return impl_->exposure.bias.at(frame); }

Trajectory SyntheticSequence::GroundTruth() const {
  Trajectory t;
  for (size_t i = 0; i < size(); ++i) {
    t.world_from_cam.push_back(WorldFromCam(i));
    t.timestamps_s.push_back(0.1 * static_cast<double>(i));
  }
  return t;
}

SynthRay SyntheticSequence::Cast(size_t frame, double u, double v) const {
  DEVO_CHECK(frame < size(), "frame out of range");
  const Pose& pose = WorldFromCam(frame);
  const auto view = impl_->ViewOf(frame);
  const synth::RayHit hit =
      impl_->world.Trace(*view, impl_->RayDirection(pose, u, v), 1.0 / impl_->camera.fx);
  return {hit.sky ? 0.0 : hit.t, hit.moving};
}

SynthFrame SyntheticSequence::Render(size_t frame) const {
  DEVO_CHECK(frame < size(), "frame out of range");
  const Impl& m = *impl_;
  const int w = m.camera.width, h = m.camera.height, k = m.options.supersample;
  SynthFrame out;
  out.world_from_cam = WorldFromCam(frame);
  out.gain = Gain(frame);
  out.bias = Bias(frame);
  out.timestamp_s = 0.1 * static_cast<double>(frame);
  out.image.create(h, w, CV_8UC3);
  out.depth_m.create(h, w, CV_32FC1);
  out.moving.create(h, w, CV_8UC1);
  const auto view = m.ViewOf(frame);
  const double footprint_per_t = 1.0 / m.camera.fx;

  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    std::mt19937_64 noise_rng;
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int r = rows.start; r < rows.end; ++r) {
      // Noise seeded per row and frame: identical bytes whatever the thread split.
      noise_rng.seed(m.options.seed * 1000003ULL + frame * 7919ULL + static_cast<uint64_t>(r));
      auto* rgb = out.image.ptr<cv::Vec3b>(r);
      auto* depth = out.depth_m.ptr<float>(r);
      auto* moving = out.moving.ptr<uint8_t>(r);
      for (int c = 0; c < w; ++c) {
        const synth::RayHit centre =
            m.world.Trace(*view, m.RayDirection(out.world_from_cam, c, r), footprint_per_t);
        depth[c] = centre.sky ? 0.0f : static_cast<float>(centre.t);
        moving[c] = centre.moving ? 255 : 0;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        if (k == 1) {
          sum = centre.colour;
        } else {
          for (int i = 0; i < k; ++i) {
            for (int j = 0; j < k; ++j) {
              const double du = (j + 0.5) / k - 0.5, dv = (i + 0.5) / k - 0.5;
              sum += m.world
                         .Trace(*view, m.RayDirection(out.world_from_cam, c + du, r + dv),
                                footprint_per_t)
                         .colour;
            }
          }
          sum /= static_cast<float>(k * k);
        }
        for (int ch = 0; ch < 3; ++ch) {
          double value = out.gain * sum[ch] + out.bias;
          if (m.options.noise_sigma > 0.0) value += m.options.noise_sigma * gauss(noise_rng);
          // RGB radiance -> BGR bytes.
          rgb[c][2 - ch] =
              cv::saturate_cast<uint8_t>(std::lround(255.0 * std::clamp(value, 0.0, 1.0)));
        }
      }
    }
  });
  const int f = static_cast<int>(frame);
  if (synth::HasFault(m.faults, FaultKind::kBlack, f)) out.image.setTo(cv::Scalar::all(0));
  if (synth::HasFault(m.faults, FaultKind::kBlur, f)) {
    const int length = std::max(3, w / 80);
    cv::blur(out.image, out.image, cv::Size(length, 1), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  }
  return out;
}

void WriteKittiSequence(const SyntheticSequence& sequence, const std::filesystem::path& root) {
  const SynthOptions& o = sequence.options();
  const auto faults = synth::ParseFrameFaults(o.faults, o.frames);
  const auto dir = root / "sequences" / o.sequence;
  const PinholeCamera& cam = sequence.camera();
  // Cameras 0 and 2 share a centre here (P0 = P2); 1 and 3 sit 0.54 m to the right.
  std::string calib;
  for (int i = 0; i < 4; ++i) {
    const double tx = (i % 2 == 1) ? -cam.fx * 0.54 : 0.0;
    calib += fmt::format(
        "P{}: {:.12e} 0.000000000000e+00 {:.12e} {:.12e} 0.000000000000e+00 {:.12e} "
        "{:.12e} 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 "
        "1.000000000000e+00 0.000000000000e+00\n",
        i, cam.fx, cam.cx, tx, cam.fy, cam.cy);
  }
  calib += "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";
  WriteFileAtomically(dir / "calib.txt", calib);
  std::string times, brightness;
  for (size_t i = 0; i < sequence.size(); ++i) {
    times += fmt::format("{:.6e}\n", 0.1 * static_cast<double>(i));
    brightness += fmt::format("{:.9f} {:.9f}\n", sequence.Gain(i), sequence.Bias(i));
  }
  WriteFileAtomically(dir / "times.txt", times);
  WriteFileAtomically(dir / "brightness.txt", brightness);
  WriteFileAtomically(
      dir / "synth.json",
      fmt::format("{{\n  \"generator\": \"devo synth\",\n  \"seed\": {},\n  \"frames\": {},\n"
                  "  \"width\": {},\n  \"height\": {},\n  \"supersample\": {},\n"
                  "  \"noise_sigma\": {},\n  \"brightness_changes\": {},\n  \"stops\": {},\n"
                  "  \"moving_objects\": {},\n  \"camera_height_m\": {},\n"
                  "  \"faults\": \"{}\",\n  \"look\": \"{}\"\n}}\n",
                  o.seed, o.frames, o.width, o.height, o.supersample, o.noise_sigma,
                  o.brightness_changes, o.stops, o.moving_objects,
                  synth::LookByName(o.look).camera_height_m, o.faults, o.look));
  WriteTrajectory(root / "poses" / (o.sequence + ".txt"), sequence.GroundTruth(),
                  TrajectoryFormat::kKitti);

  Progress progress("frames", sequence.size());
  for (size_t i = 0; i < sequence.size(); ++i) {
    const SynthFrame f = sequence.Render(i);
    const std::string name = fmt::format("{:06d}.png", i);
    WriteImage(dir / "image_2" / name, f.image);
    cv::Mat grey;
    cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
    WriteImage(dir / "image_0" / name, grey);
    if (synth::HasFault(faults, FaultKind::kCorrupt, static_cast<int>(i))) {
      for (const char* camera : {"image_2", "image_0"}) {
        const auto path = dir / camera / name;
        std::filesystem::resize_file(path, std::filesystem::file_size(path) / 3);
      }
    }
    WriteDepthPng(dir / "depth_2" / name, f.depth_m);
    WriteImage(dir / "moving_2" / name, f.moving);
    progress.Advance();
  }
}

SynthOptions ReadSynthOptions(const std::filesystem::path& synth_json) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(synth_json));
  } catch (const nlohmann::json::exception& e) {
    throw IoError(synth_json, 0, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("generator", "") != "devo synth") {
    throw IoError(synth_json, 0, "not a devo synth sequence description");
  }
  SynthOptions o;
  try {
    o.seed = j.at("seed").get<uint64_t>();
    o.frames = j.at("frames").get<int>();
    o.width = j.at("width").get<int>();
    o.height = j.at("height").get<int>();
    o.supersample = j.at("supersample").get<int>();
    o.noise_sigma = j.at("noise_sigma").get<double>();
    o.brightness_changes = j.at("brightness_changes").get<bool>();
    o.stops = j.at("stops").get<bool>();
    o.moving_objects = j.at("moving_objects").get<int>();
    o.faults = j.value("faults", std::string());
    o.look = j.value("look", std::string("default"));
  } catch (const nlohmann::json::exception& e) {
    throw IoError(synth_json, 0, std::string("missing or malformed key: ") + e.what());
  }
  if (o.frames <= 0 || o.width <= 0 || o.height <= 0 || o.supersample <= 0) {
    throw IoError(synth_json, 0, "frames, width, height and supersample must be positive");
  }
  try {
    synth::ParseFrameFaults(o.faults, o.frames);
  } catch (const ConfigError& e) {
    throw IoError(synth_json, 0, "key 'faults': " + e.message());
  }
  try {
    synth::LookByName(o.look);
  } catch (const ConfigError& e) {
    throw IoError(synth_json, 0, "key 'look': " + e.message());
  }
  return o;
}

}  // namespace devo
