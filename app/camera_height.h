// The --camera-height option of run, depth and eval-depth: metres, or "auto" for a synthetic
// sequence (its synth.json records the generator's camera height).
#pragma once

#include <filesystem>
#include <string>

namespace devo::app {

/// The height in metres that `value` names; "auto" reads `sequence_dir`/synth.json. Throws
/// ConfigError (option) or IoError (file) with the reason.
double ResolveCameraHeight(const std::string& value, const std::filesystem::path& sequence_dir);

}  // namespace devo::app
