#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "app/commands.h"
#include "core/common/error.h"
#include "core/synth/synthetic_sequence.h"

namespace devo::app {

void RegisterSynth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  auto out = std::make_shared<std::filesystem::path>();
  auto preset = std::make_shared<std::string>("kitti");
  auto width = std::make_shared<int>(0), height = std::make_shared<int>(0);
  auto no_brightness = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "synth", "Make a synthetic KITTI-format street sequence with exact depth, poses and masks");
  cmd->add_option("--out", *out, "Dataset root to write (sequences/NN/..., poses/NN.txt)")
      ->required();
  cmd->add_option("--frames", o->frames, "Number of frames (10 Hz)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "World and path seed: one seed, one world")
      ->capture_default_str();
  cmd->add_option("--preset", *preset, "Resolution preset: kitti (1242x375) or small (640x192)")
      ->check(CLI::IsMember({"kitti", "small"}))
      ->capture_default_str();
  cmd->add_option("--width", *width, "Image width (overrides the preset; intrinsics scale along)");
  cmd->add_option("--height", *height, "Image height (overrides the preset)");
  cmd->add_option("--sequence", o->sequence, "Sequence id in the layout")->capture_default_str();
  cmd->add_option("--supersample", o->supersample, "k x k samples a pixel (anti-aliasing)")
      ->capture_default_str();
  cmd->add_option("--noise", o->noise_sigma, "Sensor noise sigma in [0, 1] intensity")
      ->capture_default_str();
  cmd->add_option("--moving", o->moving_objects, "Cars driving on the road")->capture_default_str();
  cmd->add_flag("--stops", o->stops, "Let the car stop now and then");
  cmd->add_flag("--no-brightness", *no_brightness, "Constant exposure (gain 1, bias 0)");
  cmd->add_option("--look", o->look,
                  "Appearance: default, overcast, low-sun (cast shadows), autumn (another "
                  "palette), tall-camera (2.2 m, focal x0.75), suburb (another layout: lawns, "
                  "trees, hedges, houses set back), summer (the suburb under a high sun: dappled "
                  "shadows, the sun and the road's brightness drawn per world)")
      ->capture_default_str();
  cmd->add_option("--faults", o->faults,
                  "Faults to inject, comma-separated: black@F (a black frame), freeze@A-B (the "
                  "camera stands still), exposure@A-B (exposure x2), blur@F (motion blur), "
                  "corrupt@F (truncated PNG files); e.g. black@40,freeze@60-64");
  cmd->callback([=] {
    SynthOptions options = SynthPreset(*preset);
    options.frames = o->frames;
    options.seed = o->seed;
    options.sequence = o->sequence;
    options.supersample = o->supersample;
    options.noise_sigma = o->noise_sigma;
    options.moving_objects = o->moving_objects;
    options.stops = o->stops;
    options.brightness_changes = !*no_brightness;
    options.faults = o->faults;
    options.look = o->look;
    if (*width > 0) options.width = *width;
    if (*height > 0) options.height = *height;
    const SyntheticSequence sequence(options);
    std::fprintf(stderr, "synth: seed %llu, %d frames, %dx%d, %dx%d supersampling%s%s -> %s\n",
                 static_cast<unsigned long long>(options.seed), options.frames, options.width,
                 options.height, options.supersample, options.supersample,
                 options.faults.empty() ? "" : ", faults ", options.faults.c_str(), out->c_str());
    WriteKittiSequence(sequence, *out);
    std::printf("synth: wrote %s/sequences/%s (%zu frames, path %.1f m) and %s/poses/%s.txt\n",
                out->c_str(), options.sequence.c_str(), sequence.size(),
                sequence.GroundTruth().PathLength(), out->c_str(), options.sequence.c_str());
  });
}

}  // namespace devo::app
