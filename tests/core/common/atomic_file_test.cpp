#include "core/common/atomic_file.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/common/error.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

size_t CountEntries(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, WritesAndReplacesWithoutLeavingTemporaries) {
  testing::TempDir dir;
  const auto target = dir / "sub/out.txt";
  WriteFileAtomically(target, "first");
  EXPECT_EQ(Slurp(target), "first");
  WriteFileAtomically(target, "second version");
  EXPECT_EQ(Slurp(target), "second version");
  EXPECT_EQ(CountEntries(target.parent_path()), 1u);
}

TEST(AtomicFile, FailingWriterLeavesThePreviousFileIntact) {
  testing::TempDir dir;
  const auto target = dir / "traj.txt";
  WriteFileAtomically(target, "complete earlier version");
  EXPECT_THROW(WriteThroughTemporary(target,
                                     [](const std::filesystem::path& tmp) {
                                       std::ofstream(tmp) << "half";
                                       throw IoError(tmp, 0, "simulated crash");
                                     }),
               IoError);
  EXPECT_EQ(Slurp(target), "complete earlier version");
  EXPECT_EQ(CountEntries(dir.path()), 1u);
}

TEST(AtomicFile, TemporaryKeepsTheExtension) {
  testing::TempDir dir;
  std::filesystem::path seen;
  WriteThroughTemporary(dir / "plot.png", [&](const std::filesystem::path& tmp) {
    seen = tmp;
    std::ofstream(tmp) << "x";
  });
  EXPECT_EQ(seen.extension(), ".png");
  EXPECT_EQ(seen.parent_path(), dir.path());
}

TEST(AtomicFile, WriterThatProducesNothingIsAnError) {
  testing::TempDir dir;
  EXPECT_THROW(WriteThroughTemporary(dir / "x.txt", [](const std::filesystem::path&) {}), IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.txt"));
}

TEST(AtomicFile, StaleTemporariesOfAnotherProcessAreRemoved) {
  // What a process killed in the middle of a write leaves (".state.tmp-<pid>-<n>.json"),
  // here and in a subfolder, goes; this process's own temporaries, ordinary hidden files and
  // names that only look alike stay.
  testing::TempDir dir;
  const std::string self = std::to_string(::getpid());
  const std::string other = std::to_string(::getpid() + 100000);
  const std::vector<std::string> stale{".state.tmp-" + other + "-6.json",
                                       "keyframes/.000004_depth.tmp-" + other + "-0.png"};
  const std::vector<std::string> kept{".state.tmp-" + self + "-3.json",
                                      ".hidden.json",
                                      "state.tmp-" + other + "-1.json",  // not hidden
                                      ".a.tmp-" + other + "-x.json",     // no counter
                                      ".a.tmp--2.json",
                                      "state.json"};
  for (const auto& name : stale) WriteFileAtomically(dir / name, "{\"half");
  for (const auto& name : kept) WriteFileAtomically(dir / name, "{}");
  EXPECT_EQ(RemoveStaleTemporaries(dir.path()), stale.size());
  for (const auto& name : stale) EXPECT_FALSE(std::filesystem::exists(dir / name)) << name;
  for (const auto& name : kept) EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  EXPECT_EQ(RemoveStaleTemporaries(dir.path()), 0u);
  EXPECT_EQ(RemoveStaleTemporaries(dir / "absent"), 0u);
}

}  // namespace
}  // namespace devo
