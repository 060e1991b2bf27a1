#include "core/common/progress.h"

#include <gtest/gtest.h>

namespace devo {
namespace {

TEST(Progress, DescribesCountRateAndEta) {
  EXPECT_EQ(Progress::Describe(5, 10, 2.0, "frames"), "5/10 frames (50%), 2.50 frames/s, ETA 0:02");
  EXPECT_EQ(Progress::Describe(10, 4000, 10.0, "steps"),
            "10/4000 steps (0%), 1.00 steps/s, ETA 1:06:30");
  EXPECT_EQ(Progress::Describe(8, 8, 4.0, "frames"),
            "8/8 frames (100%), 2.00 frames/s, 0:04 elapsed");
  EXPECT_EQ(Progress::Describe(0, 8, 0.0, "frames"),
            "0/8 frames (0%), 0.00 frames/s, 0:00 elapsed");
}

}  // namespace
}  // namespace devo
