// Map fusion against the generator's exact surfaces, and map files read back with OctoMap's
// and PCL's own readers.
#include "mapping/map_builder.h"

#include "mapping/background_fusion.h"
#include "mapping/map_accuracy.h"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>

#include "core/common/error.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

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

TEST(MapAccuracy, PrecisionAndRecallByHand) {
  // Truth: voxels (0..9, 0, 0) at 0.5 m. The map: (0..4, 0, 0) right, (6, 1, 1) within one
  // voxel of (5..7, 0, 0), (20, 0, 0) and (3, 5, 0) wrong. Precision 6/8; recall: truth
  // voxels near an occupied one are 0..7 (0..4 direct, 5 via (4, 0, 0) and (6, 1, 1), 6 and 7
  // via (6, 1, 1)): 8/10.
  std::set<VoxelKey> truth;
  for (int64_t x = 0; x < 10; ++x) truth.insert({x, 0, 0});
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(9);
  for (int x = 0; x < 5; ++x) centres.emplace_back(0.25 + 0.5 * x, 0.25, 0.25);
  centres.emplace_back(3.25, 0.75, 0.75);  // voxel (6, 1, 1)
  centres.emplace_back(3.26, 0.76, 0.74);  // the same voxel again: counted once
  centres.emplace_back(10.25, 0.25, 0.25);
  centres.emplace_back(1.75, 2.75, 0.25);
  const MapAccuracy a = CompareVoxels(centres, truth, 0.5);
  EXPECT_EQ(a.occupied, 8u);
  EXPECT_EQ(a.truth, 10u);
  EXPECT_DOUBLE_EQ(a.precision, 6.0 / 8.0);
  EXPECT_DOUBLE_EQ(a.recall, 8.0 / 10.0);
  EXPECT_EQ(VoxelOf(Eigen::Vector3d(-0.01, 0.0, 0.49), 0.5).x, -1);
}

TEST_F(MapFixture, OccupiedVoxelsMatchTheTrueSurfaces) {
  MapSettings s;
  s.resolution_m = 0.25;
  s.max_range_m = 20;
  s.pixel_step = 1;
  MapBuilder map(s);
  for (const auto& f : Frames()) map.Insert(Keyframe(f));
  // The truth: the analytic surfaces the same cameras see, cast at twice the pixel density.
  std::vector<size_t> frames;
  for (size_t fi = 0; fi < Frames().size(); ++fi) frames.push_back(fi * 2);
  const std::set<VoxelKey> truth =
      TrueSurfaceVoxels(*Sequence(), frames, s.resolution_m, s.min_depth_m, s.max_range_m);
  const MapAccuracy a = CompareVoxels(map.OccupiedCentres(), truth, s.resolution_m);
  ASSERT_GT(a.occupied, 1000u);
  const double precision = a.precision, recall = a.recall;
  const size_t occupied = a.occupied;
  std::printf(
      "map vs analytic surfaces at 0.25 m (one-voxel tolerance): %zu occupied, %zu true, "
      "precision %.3f, recall %.3f\n",
      occupied, truth.size(), precision, recall);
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

TEST_F(MapFixture, LazyFusionGivesTheTreeOfEagerUpdates) {
  // MapBuilder updates the leaves lazily and prunes once per doubling and before a save; the
  // saved tree must be OctoMap's eager one (every ray's inner nodes updated and pruned at
  // once), built here from the same rays.
  devo::testing::TempDir dir;
  MapSettings s;
  s.pixel_step = 2;
  s.max_range_m = 20;
  s.weighting = false;  // every sampled pixel at or beyond min_depth is a ray
  MapBuilder map(s);
  octomap::OcTree eager(s.resolution_m);
  eager.setProbHit(s.prob_hit);
  eager.setProbMiss(s.prob_miss);
  eager.setClampingThresMin(s.clamp_min);
  eager.setClampingThresMax(s.clamp_max);
  // Three passes over the frames: more nodes whose eight children agree, which eager updates
  // prune at once and the lazy tree only when it is pruned.
  for (int pass = 0; pass < 3; ++pass) {
    for (const auto& f : Frames()) {
      const MapKeyframe k = Keyframe(f);
      map.Insert(k);
      const Eigen::Matrix3d r = k.world_from_cam.topLeftCorner<3, 3>();
      const Eigen::Vector3d t = k.world_from_cam.topRightCorner<3, 1>();
      octomap::Pointcloud scan;
      for (int v = 0; v < k.depth_m.rows; v += s.pixel_step) {
        for (int u = 0; u < k.depth_m.cols; u += s.pixel_step) {
          const float d = k.depth_m.at<float>(v, u);
          if (!(d > 0) || !std::isfinite(d) || d < s.min_depth_m) continue;
          const Eigen::Vector3d pw = r * Eigen::Vector3d((u - k.camera.cx) / k.camera.fx * d,
                                                         (v - k.camera.cy) / k.camera.fy * d, d) +
                                     t;
          scan.push_back(static_cast<float>(pw.x()), static_cast<float>(pw.y()),
                         static_cast<float>(pw.z()));
        }
      }
      eager.insertPointCloud(scan,
                             octomap::point3d(static_cast<float>(t.x()), static_cast<float>(t.y()),
                                              static_cast<float>(t.z())),
                             s.max_range_m, /*lazy_eval=*/false, /*discretize=*/true);
    }
  }
  map.Save({}, dir / "m.ot", {}, {});
  std::ifstream in(dir / "m.ot", std::ios::binary);
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(in));
  auto* lazy = dynamic_cast<octomap::ColorOcTree*>(read.get());
  ASSERT_NE(lazy, nullptr);
  ASSERT_GT(eager.size(), 10000u);
  // The same pruned structure and, leaf by leaf, the same log-odds (the inner nodes too).
  EXPECT_EQ(lazy->size(), eager.size());
  EXPECT_EQ(lazy->getNumLeafNodes(), eager.getNumLeafNodes());
  size_t leaves = 0, occupied = 0, merged = 0;
  for (auto it = eager.begin_leafs(); it != eager.end_leafs(); ++it) {
    const octomap::ColorOcTreeNode* n = lazy->search(it.getKey(), it.getDepth());
    ASSERT_NE(n, nullptr);
    EXPECT_NEAR(n->getLogOdds(), it->getLogOdds(), 1e-4f);
    ++leaves;
    if (it.getDepth() < eager.getTreeDepth()) ++merged;
    if (eager.isNodeOccupied(*it)) ++occupied;
  }
  EXPECT_GT(occupied, 1000u);
  EXPECT_GT(merged, 1000u);  // eager updates pruned: the lazy tree had to be pruned too
  EXPECT_NEAR(lazy->getRoot()->getLogOdds(), eager.getRoot()->getLogOdds(), 1e-4f);
  std::printf("eager and lazy fusion: %zu leaves (%zu merged), %zu occupied, the same log-odds\n",
              leaves, merged, occupied);
}

TEST_F(MapFixture, BackgroundFusionBuildsTheMapOfInsertsInOrder) {
  // The same keyframes, fused on the background thread (two waiting at most) and directly:
  // the saved trees are the same byte for byte; a bad keyframe's error comes back from Wait.
  devo::testing::TempDir dir;
  MapSettings s;
  s.pixel_step = 2;
  s.min_spacing_m = 1.0;  // the spacing rule depends on the order
  MapBuilder direct(s), queued(s);
  {
    BackgroundFusion fusion(&queued, 2);
    for (const auto& f : Frames()) {
      direct.Insert(Keyframe(f));
      fusion.Push(Keyframe(f));
    }
    fusion.Wait();
    EXPECT_GT(fusion.fused_ms(), 0.0);
  }
  const MapStats a = direct.Save(dir / "a.bt", {}, {}, {});
  const MapStats b = queued.Save(dir / "b.bt", {}, {}, {});
  EXPECT_EQ(a.points_inserted, b.points_inserted);
  EXPECT_EQ(a.nodes, b.nodes);
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_GT(bytes(dir / "a.bt").size(), 1000u);
  EXPECT_EQ(bytes(dir / "a.bt"), bytes(dir / "b.bt"));

  MapBuilder other(s);
  BackgroundFusion fusion(&other);
  MapKeyframe bad = Keyframe(Frames().front());
  bad.depth_m.convertTo(bad.depth_m, CV_8U);  // MapBuilder::Insert refuses it
  fusion.Push(bad);
  EXPECT_THROW(fusion.Wait(), std::exception);
}

TEST(MapBuilder, KeyframesCloserThanTheSpacingAreSkipped) {
  // Keyframes 0.5 m apart along z with a 1.2 m spacing: the first, the fourth (1.5 m from
  // it) and the fifth turned 15 deg are fused; the others are not, and add no point.
  MapSettings s;
  s.min_spacing_m = 1.2;
  s.min_turn_deg = 10;
  MapBuilder map(s);
  std::vector<bool> fused;
  size_t points = 0;
  for (int i = 0; i < 5; ++i) {
    MapKeyframe k;
    k.depth_m = cv::Mat(24, 32, CV_32FC1, cv::Scalar(5.0f));
    k.camera = {30, 30, 15.5, 11.5, 32, 24};
    k.world_from_cam(2, 3) = 0.5 * i;
    if (i == 4) {
      k.world_from_cam(2, 3) = 1.6;
      k.world_from_cam.topLeftCorner<3, 3>() =
          Eigen::AngleAxisd(15 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    }
    fused.push_back(map.Insert(k));
    EXPECT_EQ(map.Stats().points_inserted > points, fused.back()) << i;
    points = map.Stats().points_inserted;
  }
  EXPECT_EQ(fused, (std::vector<bool>{true, false, false, true, true}));
}

TEST(MapFiles, AnEmptyMapIsSavedNotACrash) {
  // Every pixel filtered out (here: all beyond the range) leaves an empty tree and cloud;
  // OctoMap's ColorOcTree crashed on updateInnerOccupancy of an empty tree and PCL refuses
  // an empty PLY. Both are written, and the octree reads back with no voxel.
  devo::testing::TempDir dir;
  MapSettings s;
  s.max_range_m = 0.5;
  MapBuilder map(s);
  MapKeyframe k;
  k.bgr = cv::Mat(24, 32, CV_8UC3, cv::Scalar(90, 90, 90));
  k.depth_m = cv::Mat(24, 32, CV_32FC1, cv::Scalar(10.0f));
  k.camera = {30, 30, 15.5, 11.5, 32, 24};
  map.Insert(k);
  const MapStats st = map.Save(dir / "m.bt", dir / "m.ot", dir / "c.pcd", dir / "c.ply");
  EXPECT_EQ(st.occupied_voxels, 0u);
  EXPECT_EQ(st.cloud_points, 0u);
  for (const char* f : {"m.bt", "m.ot", "c.pcd", "c.ply"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  EXPECT_EQ(ReadMapFile(dir / "m.ot").occupied, 0u);
}

TEST(MapFiles, TheCloudIsThinnedOnAnyExtent) {
  // Two keyframes 10 km apart: at 0.1 m the bounding box has more voxels than PCL's VoxelGrid
  // can number in 32 bits (it then returns the cloud unfiltered); the map's thinning still
  // leaves one point per occupied 0.1 m voxel.
  devo::testing::TempDir dir;
  MapSettings s;
  s.pixel_step = 1;
  s.outlier_removal = false;
  MapBuilder map(s);
  std::set<std::array<int, 3>> voxels;
  const float inverse_leaf = 1.0f / static_cast<float>(s.cloud_voxel_m);
  for (const double offset : {0.0, 10000.0}) {
    MapKeyframe k;
    k.bgr = cv::Mat(24, 32, CV_8UC3, cv::Scalar(40, 90, 140));
    k.depth_m = cv::Mat(24, 32, CV_32FC1, cv::Scalar(5.0f));
    k.camera = {300, 300, 15.37, 11.61, 32, 24};
    k.world_from_cam.topRightCorner<3, 1>() = Eigen::Vector3d(offset, 0.0, offset);
    map.Insert(k);
    for (int v = 0; v < 24; ++v) {
      for (int u = 0; u < 32; ++u) {
        const std::array<float, 3> p{static_cast<float>((u - 15.37) / 300.0 * 5.0 + offset),
                                     static_cast<float>((v - 11.61) / 300.0 * 5.0),
                                     static_cast<float>(5.0 + offset)};
        voxels.insert({static_cast<int>(std::floor(p[0] * inverse_leaf)),
                       static_cast<int>(std::floor(p[1] * inverse_leaf)),
                       static_cast<int>(std::floor(p[2] * inverse_leaf))});
      }
    }
  }
  const MapStats st = map.Save({}, {}, dir / "c.pcd", {});
  EXPECT_EQ(st.points_inserted, 2u * 24u * 32u);
  EXPECT_EQ(st.cloud_points, voxels.size());  // unfiltered it would be 1536
  EXPECT_LT(voxels.size(), 200u);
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
