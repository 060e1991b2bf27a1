#include "core/net/checkpoint.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/text_parse.h"

namespace devo::net {
namespace fs = std::filesystem;
using nlohmann::json;

DevNetConfig ConfigFromSpec(const ModelSpec& s) {
  DevNetConfig c;
  c.depth_layers = s.depth_layers;
  c.pose_layers = s.pose_layers;
  c.planes = s.planes;
  c.height = s.height;
  c.width = s.width;
  c.min_depth_m = s.min_depth_m;
  c.max_depth_m = s.max_depth_m;
  c.embedding_frequencies = s.embedding_frequencies;
  c.decoder = s.decoder;
  c.softplus_density = s.softplus_density;
  c.render.normalize_weights = s.normalize_weights;
  c.render.last_interval_m = s.last_interval_m;
  c.fx_norm = s.fx_norm;
  c.fy_norm = s.fy_norm;
  c.cx_norm = s.cx_norm;
  c.cy_norm = s.cy_norm;
  return c;
}

ModelSpec SpecFromConfig(const DevNetConfig& c) {
  ModelSpec s;
  s.depth_layers = c.depth_layers;
  s.pose_layers = c.pose_layers;
  s.planes = static_cast<int>(c.planes);
  s.height = static_cast<int>(c.height);
  s.width = static_cast<int>(c.width);
  s.min_depth_m = c.min_depth_m;
  s.max_depth_m = c.max_depth_m;
  s.embedding_frequencies = static_cast<int>(c.embedding_frequencies);
  s.decoder = c.decoder;
  s.softplus_density = c.softplus_density;
  s.normalize_weights = c.render.normalize_weights;
  s.last_interval_m = c.render.last_interval_m;
  s.fx_norm = c.fx_norm;
  s.fy_norm = c.fy_norm;
  s.cx_norm = c.cx_norm;
  s.cy_norm = c.cy_norm;
  return s;
}

namespace {

json ToJson(const ModelSpec& s) {
  return json{{"format", "devo-devnet-1"},
              {"depth_layers", s.depth_layers},
              {"pose_layers", s.pose_layers},
              {"planes", s.planes},
              {"height", s.height},
              {"width", s.width},
              {"min_depth_m", s.min_depth_m},
              {"max_depth_m", s.max_depth_m},
              {"embedding_frequencies", s.embedding_frequencies},
              {"decoder", s.decoder},
              {"softplus_density", s.softplus_density},
              {"normalize_weights", s.normalize_weights},
              {"last_interval_m", s.last_interval_m},
              {"intrinsics_normalised", {s.fx_norm, s.fy_norm, s.cx_norm, s.cy_norm}},
              {"normalisation", s.normalisation},
              {"storage", s.storage},
              {"step", s.step},
              {"note", s.note},
              {"metres_per_unit", s.metres_per_unit},
              {"scale_source", s.scale_source}};
}

void ConvertFloating(torch::nn::Module& module, torch::ScalarType from, torch::ScalarType to) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) {
    if (p.scalar_type() == from) p.set_data(p.to(to));
  }
  for (auto& b : module.buffers()) {
    if (b.scalar_type() == from) b.set_data(b.to(to));
  }
}

// Serialises into memory first: torch::save to a file names the archive's root folder after
// the (temporary) file, which would make identical weights differ byte for byte.
void WriteModuleFile(const fs::path& path, DevNet& model) {
  std::ostringstream bytes;
  torch::save(model, bytes);
  WriteFileAtomically(path, bytes.str());
}

void HalveFloatingTensors(torch::nn::Module& module) {
  ConvertFloating(module, torch::kFloat32, torch::kFloat16);
}

}  // namespace

DevNet CopyModel(DevNet& model) {
  DevNet copy(model->config());
  torch::NoGradGuard no_grad;
  auto dst_p = copy->named_parameters();
  for (const auto& p : model->named_parameters()) dst_p[p.key()].copy_(p.value());
  auto dst_b = copy->named_buffers();
  for (const auto& b : model->named_buffers()) dst_b[b.key()].copy_(b.value());
  return copy;
}

void BlendModels(DevNet& model, DevNet& other, double share) {
  TORCH_CHECK(share >= 0 && share <= 1, "BlendModels: share must be in [0, 1]");
  torch::NoGradGuard no_grad;
  auto blend = [share](const torch::OrderedDict<std::string, torch::Tensor>& into,
                       const torch::OrderedDict<std::string, torch::Tensor>& from) {
    TORCH_CHECK(into.size() == from.size(), "BlendModels: the models differ in architecture");
    for (const auto& t : into) {
      const torch::Tensor* o = from.find(t.key());
      TORCH_CHECK(o != nullptr && o->sizes() == t.value().sizes(),
                  "BlendModels: the models differ in ", t.key());
      if (!t.value().is_floating_point()) continue;
      t.value().lerp_(o->to(t.value().dtype()), share);
    }
  };
  blend(model->named_parameters(), other->named_parameters());
  blend(model->named_buffers(), other->named_buffers());
}

void SaveModel(const fs::path& dir, DevNet& model, const ModelSpec& spec_in) {
  TORCH_CHECK(!model->folded(),
              "a model whose BatchNorms were folded for inference cannot be saved");
  ModelSpec spec = SpecFromConfig(model->config());
  spec.step = spec_in.step;
  spec.note = spec_in.note;
  spec.storage = spec_in.storage;
  spec.metres_per_unit = spec_in.metres_per_unit;
  spec.scale_source = spec_in.scale_source;
  fs::create_directories(dir);
  if (spec.storage == "float16") {
    // A half-precision copy: every floating tensor halved, the model itself untouched.
    DevNet copy = CopyModel(model);
    HalveFloatingTensors(*copy);
    WriteModuleFile(dir / "model.pt", copy);
  } else {
    WriteModuleFile(dir / "model.pt", model);
  }
  WriteFileAtomically(dir / "meta.json", ToJson(spec).dump(2) + "\n");
}

void WriteModelSpec(const fs::path& dir, const ModelSpec& spec) {
  ReadModelSpec(dir);  // refuses a folder that is not a model
  WriteFileAtomically(dir / "meta.json", ToJson(spec).dump(2) + "\n");
}

ModelSpec ReadModelSpec(const fs::path& dir) {
  const fs::path path = dir / "meta.json";
  if (!fs::is_directory(dir)) throw IoError(dir, 0, "model folder not found");
  json j;
  try {
    j = json::parse(ReadTextFile(path));
  } catch (const json::parse_error& e) {
    throw IoError(path, 0, fmt::format("not valid JSON ({})", e.what()));
  }
  static constexpr const char* kKeys[] = {"format",
                                          "depth_layers",
                                          "pose_layers",
                                          "planes",
                                          "height",
                                          "width",
                                          "min_depth_m",
                                          "max_depth_m",
                                          "embedding_frequencies",
                                          "decoder",
                                          "softplus_density",
                                          "normalize_weights",
                                          "last_interval_m",
                                          "intrinsics_normalised",
                                          "normalisation",
                                          "storage",
                                          "step",
                                          "note",
                                          "metres_per_unit",
                                          "scale_source"};
  for (const auto& item : j.items()) {
    if (std::find(std::begin(kKeys), std::end(kKeys), item.key()) == std::end(kKeys)) {
      throw ConfigError(path, 0, fmt::format("unknown key '{}'", item.key()));
    }
  }
  ModelSpec s;
  try {
    if (j.at("format").get<std::string>() != "devo-devnet-1") {
      throw IoError(path, 0, "not a devo DevNet model (format must be devo-devnet-1)");
    }
    s.depth_layers = j.at("depth_layers").get<int>();
    s.pose_layers = j.at("pose_layers").get<int>();
    s.planes = j.at("planes").get<int>();
    s.height = j.at("height").get<int>();
    s.width = j.at("width").get<int>();
    s.min_depth_m = j.at("min_depth_m").get<double>();
    s.max_depth_m = j.at("max_depth_m").get<double>();
    s.embedding_frequencies = j.at("embedding_frequencies").get<int>();
    s.decoder = j.value("decoder", std::string("paper"));
    s.softplus_density = j.at("softplus_density").get<bool>();
    s.normalize_weights = j.at("normalize_weights").get<bool>();
    s.last_interval_m = j.at("last_interval_m").get<double>();
    const auto k = j.at("intrinsics_normalised").get<std::vector<double>>();
    if (k.size() != 4) throw IoError(path, 0, "intrinsics_normalised needs 4 numbers");
    s.fx_norm = k[0];
    s.fy_norm = k[1];
    s.cx_norm = k[2];
    s.cy_norm = k[3];
    s.normalisation = j.value("normalisation", s.normalisation);
    s.step = j.value("step", int64_t{0});
    s.storage = j.value("storage", std::string("float32"));
    if (s.storage != "float32" && s.storage != "float16") {
      throw IoError(path, 0,
                    fmt::format("storage must be float32 or float16, got '{}'", s.storage));
    }
    s.note = j.value("note", std::string());
    s.metres_per_unit = j.value("metres_per_unit", 0.0);
    if (!(s.metres_per_unit >= 0) || !std::isfinite(s.metres_per_unit)) {
      throw IoError(path, 0, "metres_per_unit must be a finite number >= 0 (0: unknown)");
    }
    s.scale_source = j.value("scale_source", std::string());
  } catch (const json::exception& e) {
    throw IoError(path, 0, fmt::format("malformed model description: {}", e.what()));
  }
  try {
    ConfigFromSpec(s).Validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(path, 0, e.what());
  }
  return s;
}

DevNet LoadModel(const fs::path& dir, ModelSpec* spec_out) {
  const ModelSpec spec = ReadModelSpec(dir);
  DevNet model(ConfigFromSpec(spec));
  const fs::path weights = dir / "model.pt";
  if (!fs::exists(weights)) throw IoError(weights, 0, "model weights not found");
  // torch::load replaces tensors whatever their shape: remember what the declared
  // architecture needs and compare afterwards.
  std::vector<std::pair<std::string, std::vector<int64_t>>> expected;
  for (const auto& p : model->named_parameters())
    expected.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : model->named_buffers())
    expected.emplace_back(b.key(), b.value().sizes().vec());
  if (spec.storage == "float16") HalveFloatingTensors(*model);
  try {
    torch::load(model, weights.string());
  } catch (const c10::Error& e) {
    std::string why = e.what_without_backtrace();
    if (why.size() > 200) why = why.substr(0, 200) + "...";
    throw IoError(
        weights, 0,
        fmt::format("cannot load weights (truncated, corrupt, or made for another architecture "
                    "than meta.json declares): {}",
                    why));
  }
  const auto params = model->named_parameters();
  const auto buffers = model->named_buffers();
  for (const auto& [name, sizes] : expected) {
    const torch::Tensor* t = params.find(name);
    if (t == nullptr) t = buffers.find(name);
    if (t == nullptr || t->sizes().vec() != sizes) {
      throw IoError(
          weights, 0,
          fmt::format("weights made for another architecture than meta.json declares: {} has shape "
                      "{}, expected {}",
                      name, t ? fmt::format("{}", fmt::join(t->sizes().vec(), "x")) : "none",
                      fmt::format("{}", fmt::join(sizes, "x"))));
    }
  }
  if (spec.storage == "float16") ConvertFloating(*model, torch::kFloat16, torch::kFloat32);
  model->eval();
  if (spec_out != nullptr) *spec_out = spec;
  return model;
}

}  // namespace devo::net
