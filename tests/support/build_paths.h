// Paths of this build that tests need: the source tree (configs/, models/, tools/), the devo
// binary they run as a user would, and the real KITTI fixtures beside the checkout
// (../shared/data, absent in a user's clone: tests/support/shared_data.h skips then).
#pragma once

namespace devo::testing {

/// The checkout the build was configured from (CMake's CMAKE_SOURCE_DIR).
const char* SourceDir();

/// The devo executable of this build.
const char* DevoBinary();

/// ../shared/data beside the checkout.
const char* SharedDataDir();

}  // namespace devo::testing
