// The structural check that runs before OctoMap's own readers: every truncation of a real
// map file, corrupt child bits that would send OctoMap below its 16 levels, trailing bytes and
// broken headers are IoErrors naming the file; intact files pass with OctoMap's node count.
#include "mapping/octree_file_check.h"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>

#include <fstream>
#include <iterator>
#include <string>

#include "core/common/error.h"
#include "mapping/map_builder.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void Write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

size_t DataStart(const std::string& bytes) { return bytes.find("\ndata\n") + 6; }

class OctreeFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    MapSettings s;
    s.resolution_m = 0.5;
    MapBuilder map(s);
    MapKeyframe k;
    k.depth_m = cv::Mat(30, 40, CV_32F, cv::Scalar(6));
    k.bgr = cv::Mat(30, 40, CV_8UC3, cv::Scalar(20, 120, 220));
    k.camera = {35, 35, 19.5, 14.5, 40, 30};
    map.Insert(k);
    map.Save(dir_ / "m.bt", dir_ / "m.ot", {}, {});
  }
  devo::testing::TempDir dir_;
};

TEST_F(OctreeFiles, IntactFilesPassWithOctoMapsNodeCount) {
  const OctreeFileInfo ot = CheckOctreeFile(dir_ / "m.ot");
  EXPECT_FALSE(ot.binary);
  EXPECT_EQ(ot.id, "ColorOcTree");
  EXPECT_EQ(ot.nodes, ReadMapFile(dir_ / "m.ot").nodes);
  EXPECT_GT(ot.nodes, 100u);
  const OctreeFileInfo bt = CheckOctreeFile(dir_ / "m.bt");
  EXPECT_TRUE(bt.binary);
  EXPECT_FALSE(bt.id.empty());
  EXPECT_EQ(bt.nodes, ReadMapFile(dir_ / "m.bt").nodes);
}

TEST_F(OctreeFiles, TheOtKeepsItsProbabilitiesWhenTheBtIsWrittenFirst) {
  // OctoMap's own reader. OctoMap documents that writeBinary() turns the tree into maximum
  // likelihood (every leaf at a clamping threshold) before writing; the .bt is written with
  // writeBinaryConst() so that the .ot written after it keeps its probabilities.
  std::ifstream in(dir_ / "m.ot", std::ios::binary);
  std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(in));
  auto* colour = dynamic_cast<octomap::ColorOcTree*>(tree.get());
  ASSERT_NE(colour, nullptr);
  size_t leaves = 0, between = 0;
  const float lo = colour->getClampingThresMinLog(), hi = colour->getClampingThresMaxLog();
  for (auto it = colour->begin_leafs(); it != colour->end_leafs(); ++it) {
    ++leaves;
    const float l = it->getLogOdds();
    if (l > lo + 1e-4F && l < hi - 1e-4F) ++between;
  }
  EXPECT_GT(leaves, 100u);
  EXPECT_GT(between, leaves / 10) << "leaves with probabilities strictly inside the clamp";
}

TEST_F(OctreeFiles, EveryTruncationIsAnErrorNotACrash) {
  for (const char* name : {"m.ot", "m.bt"}) {
    const std::string all = Slurp(dir_ / name);
    const size_t data = DataStart(all);
    ASSERT_LT(data, all.size());
    int checked = 0;
    // Every cut inside the node stream (stepping to keep the test short on big files), and
    // every cut inside the header.
    const size_t step = std::max<size_t>(1, (all.size() - data) / 400);
    for (size_t len = 0; len < all.size(); len += (len < data ? 1 : step)) {
      const fs::path cut = dir_ / (std::string("cut") + fs::path(name).extension().string());
      Write(cut, all.substr(0, len));
      EXPECT_THROW(CheckOctreeFile(cut), IoError) << name << " cut at " << len;
      EXPECT_THROW(ReadMapFile(cut), IoError) << name << " cut at " << len;
      ++checked;
    }
    EXPECT_GT(checked, 100) << name;
  }
}

TEST_F(OctreeFiles, ChildBitsBelowTheTreeDepthAreRefused) {
  // A .bt stream whose every node says "all eight children are inner nodes": OctoMap would
  // recurse until the bytes run out; the check stops at the 16th level.
  std::string bt = Slurp(dir_ / "m.bt");
  bt = bt.substr(0, DataStart(bt)) + std::string(100000, '\xff');
  Write(dir_ / "deep.bt", bt);
  try {
    CheckOctreeFile(dir_ / "deep.bt");
    FAIL() << "accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("16 levels"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("deep.bt"), std::string::npos) << e.what();
  }
  // The same for .ot: node data, then a child byte with every bit set, 17 times over.
  std::string ot = Slurp(dir_ / "m.ot");
  std::string chain;
  for (int i = 0; i < 17; ++i) chain += std::string(7, '\0') + '\x01';
  ot = ot.substr(0, DataStart(ot)) + chain + std::string(7, '\0') + '\0';
  Write(dir_ / "deep.ot", ot);
  EXPECT_THROW(CheckOctreeFile(dir_ / "deep.ot"), IoError);
}

TEST_F(OctreeFiles, TrailingBytesAndBadHeadersAreRefused) {
  const std::string ot = Slurp(dir_ / "m.ot");
  Write(dir_ / "tail.ot", ot + "xyz");
  EXPECT_THROW(CheckOctreeFile(dir_ / "tail.ot"), IoError);
  std::string wrong_size = ot;
  const size_t at = wrong_size.find("size ");
  wrong_size.replace(at, wrong_size.find('\n', at) - at, "size 12x");
  Write(dir_ / "size.ot", wrong_size);
  try {
    CheckOctreeFile(dir_ / "size.ot");
    FAIL() << "accepted";
  } catch (const IoError& e) {
    EXPECT_GT(e.line(), 1);  // the header line of 'size'
  }
  std::string other = ot;
  other.replace(other.find("id ColorOcTree"), 14, "id CountingOcTree");
  Write(dir_ / "other.ot", other);
  EXPECT_THROW(CheckOctreeFile(dir_ / "other.ot"), IoError);
  Write(dir_ / "wrong.bt", ot);  // a .ot named .bt
  EXPECT_THROW(CheckOctreeFile(dir_ / "wrong.bt"), IoError);
  Write(dir_ / "empty.ot", "");
  EXPECT_THROW(CheckOctreeFile(dir_ / "empty.ot"), IoError);
}

}  // namespace
}  // namespace devo
