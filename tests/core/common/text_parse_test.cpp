#include "core/common/text_parse.h"

#include <gtest/gtest.h>

#include "tests/support/error_matchers.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

TEST(ParseNumbers, ParsesExponentsSignsAndSpacing) {
  const auto v = ParseNumbers("  1 -2.5\t3e-3 +4.25E+2 ", "f.txt", 1);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 1.0);
  EXPECT_EQ(v[1], -2.5);
  EXPECT_EQ(v[2], 3e-3);
  EXPECT_EQ(v[3], 425.0);
  EXPECT_TRUE(ParseNumbers("   ", "f.txt", 1).empty());
}

TEST(ParseNumbers, RejectsNonNumbersNanAndInfWithFileAndLine) {
  EXPECT_INPUT_ERROR(ParseNumbers("1 2 x3", "poses.txt", 7), IoError, 7,
                     "poses.txt:7: 'x3' is not a number");
  EXPECT_INPUT_ERROR(ParseNumbers("1 nan", "poses.txt", 3), IoError, 3, "not finite");
  EXPECT_INPUT_ERROR(ParseNumbers("inf 1", "poses.txt", 4), IoError, 4, "not finite");
  EXPECT_INPUT_ERROR(ParseNumbers("-INF", "poses.txt", 5), IoError, 5, "not finite");
  EXPECT_INPUT_ERROR(ParseNumbers("1,5", "poses.txt", 2), IoError, 2, "not a number");
  EXPECT_INPUT_ERROR(ParseNumbers("1e999", "poses.txt", 9), IoError, 9, "out of range");
}

TEST(ParseNumbers, ExactCountIsEnforced) {
  EXPECT_EQ(ParseNumbersExactly("1 2 3", 3, "f", 1).size(), 3u);
  EXPECT_INPUT_ERROR(ParseNumbersExactly("1 2", 3, "f.txt", 12), IoError, 12,
                     "expected 3 numbers, found 2");
}

TEST(ReadTextLines, NumbersLinesAndStripsCarriageReturns) {
  testing::TempDir dir;
  const auto p = dir.Write("a.txt", "one\r\ntwo\n\nfour");
  const auto lines = ReadTextLines(p);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].text, "one");
  EXPECT_EQ(lines[1].number, 2);
  EXPECT_TRUE(IsBlank(lines[2].text));
  EXPECT_EQ(lines[3].text, "four");
}

TEST(ReadTextLines, MissingFileAndFolderAreErrors) {
  testing::TempDir dir;
  EXPECT_INPUT_ERROR(ReadTextLines(dir / "nope.txt"), IoError, 0, "file not found");
  EXPECT_INPUT_ERROR(ReadTextLines(dir.path()), IoError, 0, "is a folder");
}

}  // namespace
}  // namespace devo
