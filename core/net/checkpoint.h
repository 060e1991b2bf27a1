// Model folders: model.pt (every parameter and buffer of depth and pose networks, LibTorch
// archive) and meta.json (the ModelSpec). Written through temporary files and renames; a
// missing, truncated or mismatched file is an IoError naming it, never a crash.
#pragma once

#include <filesystem>

#include "core/net/devnet.h"
#include "core/net/model_spec.h"

namespace devo::net {

DevNetConfig ConfigFromSpec(const ModelSpec& spec);
ModelSpec SpecFromConfig(const DevNetConfig& config);

/// A deep copy of `model` (same config, every parameter and buffer copied; no gradient).
DevNet CopyModel(DevNet& model);

/// Moves `model` towards `other` in weight space (WiSE-FT, Wortsman et al. 2022): every
/// floating parameter and buffer (BatchNorm statistics too) becomes
/// share x other + (1 - share) x model; integer buffers (BatchNorm's step counts) stay.
/// `other` must have the same architecture; share is in [0, 1].
void BlendModels(DevNet& model, DevNet& other, double share);

/// Writes `model` (its config, plus `step` and `note` of `spec`) into `dir`.
void SaveModel(const std::filesystem::path& dir, DevNet& model, const ModelSpec& spec);

/// Reads meta.json (throws IoError/ConfigError naming the file and key).
ModelSpec ReadModelSpec(const std::filesystem::path& dir);

/// Rewrites meta.json of the model folder `dir` (model.pt untouched): for what describes the
/// weights without changing them (its metric scale).
void WriteModelSpec(const std::filesystem::path& dir, const ModelSpec& spec);

/// Builds the model of meta.json and loads model.pt into it.
DevNet LoadModel(const std::filesystem::path& dir, ModelSpec* spec_out = nullptr);

}  // namespace devo::net
