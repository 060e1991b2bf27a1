// Where devo reads what ships with it: the bundled model (models/) and the configuration
// files (configs/) are read from the source tree devo was built from, so a build runs from
// any folder without an install step.
#pragma once

#include <filesystem>

namespace devo::app {

/// The source tree's root, fixed when the build was configured (CMake's CMAKE_SOURCE_DIR).
std::filesystem::path SourceTree();

/// The bundled model's folder in it (`--model`'s default).
std::filesystem::path BundledModel();

}  // namespace devo::app
