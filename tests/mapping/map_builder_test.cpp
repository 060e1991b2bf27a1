// Map fusion against the generator's exact surfaces, and map files read back with OctoMap's
// and PCL's own readers.
#include "mapping/map_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>

#include "core/common/error.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

VoxelKey KeyOf(const Eigen::Vector3d& p, double res) {
  return {static_cast<int64_t>(std::floor(p.x() / res)),
          static_cast<int64_t>(std::floor(p.y() / res)),
          static_cast<int64_t>(std::floor(p.z() / res))};
}

bool NearAny(const VoxelKey& k, const std::set<VoxelKey>& set) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (set.count({k.x + dx, k.y + dy, k.z + dz}) != 0) return true;
  return false;
}

class MapFixture : public ::testing::Test {
 protected:
  static SyntheticSequence*& Sequence() {
    static SyntheticSequence* s = nullptr;
    return s;
  }
  static std::vector<SynthFrame>& Frames() {
    static std::vector<SynthFrame> f;
    return f;
  }
  static void SetUpTestSuite() {
    SynthOptions o;
    o.frames = 12;
    o.seed = 9;
    o.width = 320;
    o.height = 96;
    o.supersample = 1;
    o.moving_objects = 0;
    Sequence() = new SyntheticSequence(o);
    for (size_t i = 0; i < 12; i += 2) Frames().push_back(Sequence()->Render(i));
  }
  static void TearDownTestSuite() {
    delete Sequence();
    Frames().clear();
  }
  static MapKeyframe Keyframe(const SynthFrame& f) {
    MapKeyframe k;
    k.world_from_cam = f.world_from_cam;
    k.bgr = f.image;
    k.depth_m = f.depth_m;
    k.camera = Sequence()->camera();
    return k;
  }
};

TEST_F(MapFixture, OccupiedVoxelsMatchTheTrueSurfaces) {
  MapSettings s;
  s.resolution_m = 0.25;
  s.max_range_m = 20;
  s.pixel_step = 1;
  MapBuilder map(s);
  for (const auto& f : Frames()) map.Insert(Keyframe(f));
  // The truth: the analytic surfaces the same cameras see, cast at twice the pixel density.
  std::set<VoxelKey> truth;
  const PinholeCamera& cam = Sequence()->camera();
  for (size_t fi = 0; fi < Frames().size(); ++fi) {
    const size_t frame = fi * 2;
    const Pose& world_from_cam = Frames()[fi].world_from_cam;
    for (double v = 0; v < cam.height; v += 0.5) {
      for (double u = 0; u < cam.width; u += 0.5) {
        const SynthRay ray = Sequence()->Cast(frame, u, v);
        if (ray.depth_m <= s.min_depth_m || ray.depth_m > s.max_range_m) continue;
        const Eigen::Vector3d pc((u - cam.cx) / cam.fx * ray.depth_m,
                                 (v - cam.cy) / cam.fy * ray.depth_m, ray.depth_m);
        truth.insert(
            KeyOf(world_from_cam.topLeftCorner<3, 3>() * pc + world_from_cam.topRightCorner<3, 1>(),
                  s.resolution_m));
      }
    }
  }
  std::set<VoxelKey> occupied;
  for (const auto& c : map.OccupiedCentres()) occupied.insert(KeyOf(c, s.resolution_m));
  ASSERT_GT(occupied.size(), 1000u);
  size_t good = 0, found = 0;
  for (const auto& k : occupied) good += NearAny(k, truth) ? 1 : 0;
  for (const auto& k : truth) found += NearAny(k, occupied) ? 1 : 0;
  const double precision = static_cast<double>(good) / occupied.size();
  const double recall = static_cast<double>(found) / truth.size();
  std::printf(
      "map vs analytic surfaces at 0.25 m (one-voxel tolerance): %zu occupied, %zu true, "
      "precision %.3f, recall %.3f\n",
      occupied.size(), truth.size(), precision, recall);
  EXPECT_GE(precision, 0.9);
  EXPECT_GE(recall, 0.9);
}

TEST_F(MapFixture, FilesReadBackWithTheLibrariesReaders) {
  devo::testing::TempDir dir;
  MapSettings s;
  s.pixel_step = 2;
  MapBuilder map(s);
  for (const auto& f : Frames()) map.Insert(Keyframe(f));
  const MapStats st = map.Save(dir / "m.bt", dir / "m.ot", dir / "c.pcd", dir / "c.ply");
  const MapFileInfo bt = ReadMapFile(dir / "m.bt");
  const MapFileInfo ot = ReadMapFile(dir / "m.ot");
  EXPECT_EQ(bt.kind, "octree");
  EXPECT_EQ(bt.resolution_m, s.resolution_m);
  EXPECT_EQ(bt.nodes, st.nodes);
  EXPECT_EQ(ot.nodes, st.nodes);
  EXPECT_EQ(ot.occupied, bt.occupied);
  const MapFileInfo pcd = ReadMapFile(dir / "c.pcd");
  const MapFileInfo ply = ReadMapFile(dir / "c.ply");
  EXPECT_EQ(pcd.points, st.cloud_points);
  EXPECT_EQ(ply.points, st.cloud_points);
  EXPECT_GT(pcd.points, 1000u);
  // The cloud lies around the camera path: within the map's range of the cameras.
  const Eigen::Vector3d first = Frames().front().world_from_cam.topRightCorner<3, 1>();
  EXPECT_LT((pcd.min - first).norm(), 80.0);
  EXPECT_LT((pcd.max - first).norm(), 80.0);
  EXPECT_TRUE((pcd.min.array() <= pcd.max.array()).all());
  // Conversion: the octree's occupied centres as a cloud.
  ConvertMapFile(dir / "m.ot", dir / "voxels.pcd");
  EXPECT_EQ(ReadMapFile(dir / "voxels.pcd").points, ot.occupied);
}

TEST(MapFiles, CorruptOrTruncatedFilesAreClearErrors) {
  devo::testing::TempDir dir;
  std::ofstream(dir / "bad.bt") << "# Octomap OcTree binary file\nnot really\n";
  std::ofstream(dir / "bad.ot") << "garbage";
  std::ofstream(dir / "bad.pcd") << "VERSION .7\nFIELDS x y\n";
  EXPECT_THROW(ReadMapFile(dir / "bad.bt"), IoError);
  EXPECT_THROW(ReadMapFile(dir / "bad.ot"), IoError);
  EXPECT_THROW(ReadMapFile(dir / "bad.pcd"), IoError);
  EXPECT_THROW(ReadMapFile(dir / "missing.ot"), IoError);
  EXPECT_THROW(ReadMapFile(dir / "x.obj"), IoError);
  // A real file cut in half.
  MapSettings s;
  MapBuilder map(s);
  MapKeyframe k;
  k.depth_m = cv::Mat(40, 60, CV_32F, cv::Scalar(5));
  k.camera = {50, 50, 30, 20, 60, 40};
  map.Insert(k);
  map.Save({}, dir / "ok.ot", {}, {});
  std::ifstream in(dir / "ok.ot", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir / "cut.ot", std::ios::binary) << all.substr(0, all.size() / 2);
  EXPECT_NO_THROW(ReadMapFile(dir / "ok.ot"));
  EXPECT_THROW(ReadMapFile(dir / "cut.ot"), IoError);
}

}  // namespace
}  // namespace devo
