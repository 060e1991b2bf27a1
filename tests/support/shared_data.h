// Access to the real KITTI fixtures in ../shared/data, which a user's clone does not have:
// tests that need them skip with a message saying why.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/build_paths.h"

namespace devo::testing {

inline std::filesystem::path SharedData(const std::string& relative) {
  return std::filesystem::path(SharedDataDir()) / relative;
}

}  // namespace devo::testing

#define DEVO_REQUIRE_SHARED(relative)                                                         \
  do {                                                                                        \
    if (!std::filesystem::exists(::devo::testing::SharedData(relative))) {                    \
      GTEST_SKIP() << "fixture " << ::devo::testing::SharedData(relative)                     \
                   << " is absent (real KITTI data lives in ../shared/data beside the repo)"; \
    }                                                                                         \
  } while (false)
