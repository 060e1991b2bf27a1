#include "mapping/map_builder.h"

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <pcl/common/common.h>
#include <pcl/conversions.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/text_parse.h"
#include "mapping/octree_file_check.h"

namespace devo {
namespace fs = std::filesystem;
using Cloud = pcl::PointCloud<pcl::PointXYZRGB>;

namespace {

// The bound on uncertainty / depth for keyframe `k`: the fixed one, or the keyframe's median
// relative uncertainty times uncertainty_vs_median where that is higher.
double RelativeUncertaintyBound(const MapKeyframe& k, const MapSettings& s) {
  if (!(s.uncertainty_vs_median > 0)) return s.max_relative_uncertainty;
  std::vector<float> rel;
  for (int v = 0; v < k.depth_m.rows; v += s.pixel_step) {
    for (int u = 0; u < k.depth_m.cols; u += s.pixel_step) {
      const float d = k.depth_m.at<float>(v, u);
      const float sigma = k.uncertainty_m.at<float>(v, u);
      if (d > 0 && std::isfinite(d) && std::isfinite(sigma)) rel.push_back(sigma / d);
    }
  }
  if (rel.empty()) return s.max_relative_uncertainty;
  auto mid = rel.begin() + static_cast<std::ptrdiff_t>(rel.size() / 2);
  std::nth_element(rel.begin(), mid, rel.end());
  return std::max(s.max_relative_uncertainty, s.uncertainty_vs_median * static_cast<double>(*mid));
}

}  // namespace

struct MapBuilder::Impl {
  explicit Impl(const MapSettings& s) : settings(s), tree(s.resolution_m), cloud(new Cloud) {
    tree.setProbHit(s.prob_hit);
    tree.setProbMiss(s.prob_miss);
    tree.setClampingThresMin(s.clamp_min);
    tree.setClampingThresMax(s.clamp_max);
  }
  void Thin() {
    // Keeps the gathered cloud bounded on long runs: voxel-filter it in place. PCL's VoxelGrid
    // numbers the voxels of the cloud's bounding box in 32 bits and leaves a cloud unfiltered
    // (with a warning) when they would overflow, which a long trajectory reaches at 0.1 m
    // (it did on the 2000-frame synthetic benchmark). So it runs per cube of 1000 leaves on
    // a side (1e9 voxels, under 2^31): its voxels lie on the global grid of multiples of the
    // leaf, so the cubes' results are the whole cloud's.
    const auto leaf = static_cast<float>(settings.cloud_voxel_m);
    const double tile = 1000.0 * leaf;
    std::map<std::array<int64_t, 3>, pcl::Indices> tiles;
    for (size_t i = 0; i < cloud->size(); ++i) {
      const auto& p = (*cloud)[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      tiles[{static_cast<int64_t>(std::floor(p.x / tile)),
             static_cast<int64_t>(std::floor(p.y / tile)),
             static_cast<int64_t>(std::floor(p.z / tile))}]
          .push_back(static_cast<pcl::index_t>(i));
    }
    Cloud::Ptr out(new Cloud);
    pcl::VoxelGrid<pcl::PointXYZRGB> grid;
    grid.setInputCloud(cloud);
    grid.setLeafSize(leaf, leaf, leaf);
    for (auto& [key, indices] : tiles) {
      grid.setIndices(pcl::make_shared<pcl::Indices>(std::move(indices)));
      Cloud part;
      grid.filter(part);
      *out += part;
    }
    cloud = out;
    // Thin again once the cloud has doubled (not after every keyframe once a large map keeps
    // more than the threshold after thinning).
    thin_above = std::max<size_t>(kThinAbove, 2 * cloud->size());
  }
  // Merges the leaves that lazy insertion left unmerged (eight equal children), which keeps
  // the tree as small as eager updates would, at a cost amortised over the doubling.
  void Prune() {
    tree.prune();
    prune_above = std::max<size_t>(kPruneAbove, 2 * tree.size());
  }
  static constexpr size_t kPruneAbove = 200000;
  size_t prune_above = kPruneAbove;
  static constexpr size_t kThinAbove = 2000000;
  size_t thin_above = kThinAbove;
  MapSettings settings;
  octomap::ColorOcTree tree;
  Cloud::Ptr cloud;
  size_t inserted = 0;
  MapFilterCounts filters;
  bool fused_any = false;
  Pose last_fused = Pose::Identity();
};

MapBuilder::MapBuilder(const MapSettings& settings) : impl_(std::make_unique<Impl>(settings)) {
  if (settings.resolution_m <= 0) throw ConfigError("map.resolution_m", 0, "must be positive");
}
MapBuilder::~MapBuilder() = default;

bool MapBuilder::Insert(const MapKeyframe& k) {
  DEVO_CHECK(k.depth_m.type() == CV_32FC1, "depth must be CV_32F");
  const MapSettings& s = impl_->settings;
  if (impl_->fused_any && s.min_spacing_m > 0) {
    const Pose rel = InverseRigid(impl_->last_fused) * k.world_from_cam;
    const double turned = RotationAngleRad(rel.topLeftCorner<3, 3>()) * 180.0 / M_PI;
    if (rel.topRightCorner<3, 1>().norm() < s.min_spacing_m && turned < s.min_turn_deg) {
      return false;
    }
  }
  impl_->fused_any = true;
  impl_->last_fused = k.world_from_cam;
  const PinholeCamera& cam = k.camera;
  const Eigen::Matrix3d r = k.world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = k.world_from_cam.topRightCorner<3, 1>();
  octomap::Pointcloud scan;
  struct Colour {
    float x, y, z;
    uint8_t r, g, b;
  };
  std::vector<Colour> colours;
  const bool use_colour = s.weighting && !k.bgr.empty() && k.bgr.size() == k.depth_m.size();
  const bool use_sigma = s.weighting && s.max_relative_uncertainty > 0 && !k.uncertainty_m.empty();
  const double max_rel = use_sigma ? RelativeUncertaintyBound(k, s) : 0.0;
  MapFilterCounts& counts = impl_->filters;
  for (int v = 0; v < k.depth_m.rows; v += s.pixel_step) {
    for (int u = 0; u < k.depth_m.cols; u += s.pixel_step) {
      ++counts.sampled;
      const float d = k.depth_m.at<float>(v, u);
      if (!(d > 0) || !std::isfinite(d)) {
        ++counts.invalid;
        continue;
      }
      if (d < s.min_depth_m) {
        ++counts.below_min_depth;
        continue;
      }
      if (use_sigma && k.uncertainty_m.at<float>(v, u) > max_rel * d) {
        ++counts.too_uncertain;
        continue;
      }
      if (d > s.max_range_m) ++counts.beyond_max_range;
      const Eigen::Vector3d pc((u - cam.cx) / cam.fx * d, (v - cam.cy) / cam.fy * d, d);
      const Eigen::Vector3d pw = r * pc + t;
      scan.push_back(static_cast<float>(pw.x()), static_cast<float>(pw.y()),
                     static_cast<float>(pw.z()));
      if (use_colour && d <= s.max_range_m) {
        const cv::Vec3b c = k.bgr.at<cv::Vec3b>(v, u);
        colours.push_back({static_cast<float>(pw.x()), static_cast<float>(pw.y()),
                           static_cast<float>(pw.z()), c[2], c[1], c[0]});
      }
    }
  }
  const octomap::point3d origin(static_cast<float>(t.x()), static_cast<float>(t.y()),
                                static_cast<float>(t.z()));
  // Lazy evaluation: only the leaves are updated. The tree is pruned once it has doubled
  // (Prune), and the inner nodes' occupancy and colour are brought up to date before a save
  // (nothing reads them before: Stats and OccupiedCentres walk the leaves).
  impl_->tree.insertPointCloud(scan, origin, s.max_range_m, true, true);
  impl_->inserted += scan.size();
  for (const auto& c : colours) {
    impl_->tree.integrateNodeColor(c.x, c.y, c.z, c.r, c.g, c.b);
    pcl::PointXYZRGB p;
    p.x = c.x;
    p.y = c.y;
    p.z = c.z;
    p.r = c.r;
    p.g = c.g;
    p.b = c.b;
    impl_->cloud->push_back(p);
  }
  if (impl_->cloud->size() > impl_->thin_above) impl_->Thin();
  if (impl_->tree.size() > impl_->prune_above) impl_->Prune();
  return true;
}

size_t MapBuilder::MemoryBytes() const {
  return impl_->tree.memoryUsage() + impl_->cloud->size() * sizeof(pcl::PointXYZRGB);
}

MapStats MapBuilder::Stats() const {
  MapStats st;
  auto& tree = impl_->tree;
  st.nodes = tree.size();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) ++st.occupied_voxels;
  }
  st.points_inserted = impl_->inserted;
  st.filters = impl_->filters;
  st.cloud_points = impl_->cloud->size();
  st.memory_bytes = MemoryBytes();
  st.resolution_m = tree.getResolution();
  return st;
}

std::vector<Eigen::Vector3d> MapBuilder::OccupiedCentres() const {
  std::vector<Eigen::Vector3d> out;
  auto& tree = impl_->tree;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    // A pruned leaf may cover several voxels at the finest level: emit each of them.
    const double size = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const int n = static_cast<int>(std::lround(size / tree.getResolution()));
    const double res = tree.getResolution();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int l = 0; l < n; ++l)
          out.emplace_back(c.x() - size / 2 + (i + 0.5) * res, c.y() - size / 2 + (j + 0.5) * res,
                           c.z() - size / 2 + (l + 0.5) * res);
  }
  return out;
}

namespace {

void SaveCloud(const fs::path& path, const Cloud& cloud) {
  if (cloud.empty() && path.extension() == ".ply") {
    // PCL refuses to write an empty PLY; an empty map (every pixel filtered out) is still a
    // valid, if empty, result.
    WriteFileAtomically(path,
                        "ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
                        "property float x\nproperty float y\nproperty float z\n"
                        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                        "end_header\n");
    return;
  }
  WriteThroughTemporary(path, [&](const fs::path& tmp) {
    const int rc = path.extension() == ".ply" ? pcl::io::savePLYFileBinary(tmp.string(), cloud)
                                              : pcl::io::savePCDFileBinary(tmp.string(), cloud);
    if (rc != 0) throw IoError(path, 0, "cannot write the point cloud");
  });
}

void SaveTree(const fs::path& path, octomap::AbstractOcTree& tree, bool binary) {
  WriteThroughTemporary(path, [&](const fs::path& tmp) {
    bool ok = false;
    if (binary) {
      // writeBinaryConst: OctoMap documents that writeBinary first turns the live tree into
      // maximum likelihood and prunes it, which would strip a .ot written after it.
      const auto* occ = dynamic_cast<const octomap::AbstractOccupancyOcTree*>(&tree);
      ok = occ != nullptr && occ->writeBinaryConst(tmp.string());
    } else {
      ok = tree.write(tmp.string());
    }
    if (!ok) throw IoError(path, 0, "cannot write the octree");
  });
}

Cloud::Ptr CentresCloud(const std::vector<Eigen::Vector3d>& centres) {
  Cloud::Ptr c(new Cloud);
  for (const auto& v : centres) {
    pcl::PointXYZRGB p;
    p.x = static_cast<float>(v.x());
    p.y = static_cast<float>(v.y());
    p.z = static_cast<float>(v.z());
    p.r = p.g = p.b = 200;
    c->push_back(p);
  }
  return c;
}

}  // namespace

MapStats MapBuilder::Save(const fs::path& bt, const fs::path& ot, const fs::path& pcd,
                          const fs::path& ply) {
  // ColorOcTree::updateInnerOccupancy does not check for an empty tree (null root).
  if (impl_->tree.size() > 0) {
    impl_->tree.updateInnerOccupancy();
    impl_->Prune();
  }
  if (!bt.empty()) SaveTree(bt, impl_->tree, true);
  if (!ot.empty()) SaveTree(ot, impl_->tree, false);
  Cloud::Ptr cloud = impl_->cloud;
  if (!cloud->empty()) {
    impl_->Thin();
    cloud = impl_->cloud;
    if (impl_->settings.outlier_removal && cloud->size() > 50) {
      pcl::StatisticalOutlierRemoval<pcl::PointXYZRGB> sor;
      sor.setInputCloud(cloud);
      sor.setMeanK(20);
      sor.setStddevMulThresh(2.0);
      Cloud::Ptr out(new Cloud);
      sor.filter(*out);
      cloud = out;
    }
  }
  if (!pcd.empty()) SaveCloud(pcd, *cloud);
  if (!ply.empty()) SaveCloud(ply, *cloud);
  MapStats st = Stats();
  st.cloud_points = cloud->size();
  return st;
}

namespace {

std::unique_ptr<octomap::AbstractOccupancyOcTree> ReadTree(const fs::path& path) {
  // OctoMap's readers recurse on whatever bytes they get: check the stream first, then let
  // OctoMap parse the same bytes.
  if (!fs::exists(path)) throw IoError(path, 0, "map file not found");
  const std::string bytes = ReadTextFile(path);
  const OctreeFileInfo checked = CheckOctreeBytes(path, bytes);
  std::istringstream in(bytes);
  std::unique_ptr<octomap::AbstractOccupancyOcTree> tree;
  if (checked.binary) {
    auto binary = std::make_unique<octomap::OcTree>(0.1);
    if (binary->readBinary(in)) tree = std::move(binary);
  } else {
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(in));
    if (dynamic_cast<octomap::AbstractOccupancyOcTree*>(any.get()) != nullptr) {
      tree.reset(dynamic_cast<octomap::AbstractOccupancyOcTree*>(any.release()));
    }
  }
  if (!tree) throw IoError(path, 0, "not a readable OctoMap file: corrupt or truncated");
  if (tree->size() != checked.nodes) {
    throw IoError(
        path, 0,
        fmt::format("OctoMap read {} of the {} nodes the file holds", tree->size(), checked.nodes));
  }
  return tree;
}

Cloud::Ptr ReadCloud(const fs::path& path) {
  if (!fs::exists(path)) throw IoError(path, 0, "point cloud not found");
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    rc = path.extension() == ".ply" ? pcl::io::loadPLYFile(path.string(), blob)
                                    : pcl::io::loadPCDFile(path.string(), blob);
  } catch (const std::exception&) {
    rc = -1;
  }
  if (rc < 0) throw IoError(path, 0, "not a readable point cloud: corrupt or truncated");
  for (const char* field : {"x", "y", "z"}) {
    bool found = false;
    for (const auto& f : blob.fields) found = found || f.name == field;
    if (!found) throw IoError(path, 0, fmt::format("point cloud without a '{}' field", field));
  }
  if (blob.data.size() < static_cast<size_t>(blob.row_step) * blob.height) {
    throw IoError(path, 0, "truncated point cloud");
  }
  Cloud::Ptr c(new Cloud);
  pcl::fromPCLPointCloud2(blob, *c);
  return c;
}

template <typename Tree>
void OccupiedOf(const Tree& tree, std::vector<Eigen::Vector3d>* centres) {
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) {
      const auto c = it.getCoordinate();
      centres->emplace_back(c.x(), c.y(), c.z());
    }
  }
}

std::vector<Eigen::Vector3d> TreeOccupied(octomap::AbstractOccupancyOcTree* tree) {
  std::vector<Eigen::Vector3d> out;
  if (auto* c = dynamic_cast<octomap::ColorOcTree*>(tree)) {
    OccupiedOf(*c, &out);
  } else if (auto* o = dynamic_cast<octomap::OcTree*>(tree)) {
    OccupiedOf(*o, &out);
  }
  return out;
}

bool IsTree(const fs::path& p) { return p.extension() == ".bt" || p.extension() == ".ot"; }
bool IsCloud(const fs::path& p) { return p.extension() == ".pcd" || p.extension() == ".ply"; }

}  // namespace

MapFileInfo ReadMapFile(const fs::path& path) {
  MapFileInfo info;
  if (IsTree(path)) {
    auto tree = ReadTree(path);
    info.kind = "octree";
    info.nodes = tree->size();
    info.resolution_m = tree->getResolution();
    const auto occ = TreeOccupied(tree.get());
    info.occupied = occ.size();
    double x0, y0, z0, x1, y1, z1;
    tree->getMetricMin(x0, y0, z0);
    tree->getMetricMax(x1, y1, z1);
    info.min = {x0, y0, z0};
    info.max = {x1, y1, z1};
  } else if (IsCloud(path)) {
    const Cloud::Ptr c = ReadCloud(path);
    info.kind = "cloud";
    info.points = c->size();
    if (!c->empty()) {
      pcl::PointXYZRGB lo, hi;
      pcl::getMinMax3D(*c, lo, hi);
      info.min = {lo.x, lo.y, lo.z};
      info.max = {hi.x, hi.y, hi.z};
    }
  } else {
    throw IoError(path, 0, "unknown map format (expected .bt, .ot, .pcd or .ply)");
  }
  return info;
}

void ConvertMapFile(const fs::path& in, const fs::path& out) {
  if (!IsTree(out) && !IsCloud(out)) {
    throw IoError(out, 0, "unknown map format (expected .bt, .ot, .pcd or .ply)");
  }
  if (IsTree(in)) {
    auto tree = ReadTree(in);
    if (IsTree(out)) {
      if (out.extension() == ".ot") {
        SaveTree(out, *tree, false);
      } else {
        SaveTree(out, *tree, true);
      }
    } else {
      SaveCloud(out, *CentresCloud(TreeOccupied(tree.get())));
    }
  } else if (IsCloud(in)) {
    if (!IsCloud(out)) throw IoError(out, 0, "a point cloud converts only to .pcd or .ply");
    SaveCloud(out, *ReadCloud(in));
  } else {
    throw IoError(in, 0, "unknown map format (expected .bt, .ot, .pcd or .ply)");
  }
}

}  // namespace devo

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace devo {

void RenderMapView(const fs::path& map_file, const fs::path& png, int width, int height) {
  std::vector<Eigen::Vector3d> points;
  std::vector<cv::Vec3b> colours;
  double voxel_m = 0.1;
  if (IsTree(map_file)) {
    auto tree = ReadTree(map_file);
    points = TreeOccupied(tree.get());
    voxel_m = tree->getResolution();
  } else {
    const Cloud::Ptr c = ReadCloud(map_file);
    for (const auto& p : *c) {
      points.emplace_back(p.x, p.y, p.z);
      colours.emplace_back(p.b, p.g, p.r);
    }
  }
  if (points.empty()) throw IoError(map_file, 0, "the map is empty");
  // Camera frame of KITTI: x right, y down, z forward. View from 40 m behind and 30 m above
  // the centroid of the map, looking down at it.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  double ymin = 1e9, ymax = -1e9;
  for (const auto& p : points) {
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  // Far enough back to see most of the map: 2.5 times the 90th-percentile distance.
  std::vector<double> dist;
  dist.reserve(points.size());
  for (const auto& p : points) dist.push_back((p - centre).norm());
  std::nth_element(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(dist.size() * 9 / 10),
                   dist.end());
  const double radius = std::max(dist[dist.size() * 9 / 10], 1.0);
  const double pitch = std::atan2(30.0, 45.0);  // the centroid at the centre of the view
  const Eigen::Matrix3d r = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d eye = centre + 2.5 * radius * Eigen::Vector3d(0, -30, -45).normalized();
  const double f = 0.9 * width;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::Mat zbuf(height, width, CV_32F, cv::Scalar(1e9));
  const bool voxels = colours.empty();
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d pc = r * (points[i] - eye);
    if (pc.z() < 1) continue;
    const int u = static_cast<int>(f * pc.x() / pc.z() + width / 2.0);
    const int v = static_cast<int>(f * pc.y() / pc.z() + height / 2.0);
    const int s = std::max(1, static_cast<int>(0.8 * voxel_m * f / pc.z()));
    cv::Vec3b c;
    if (voxels) {
      const double t = (points[i].y() - ymin) / std::max(ymax - ymin, 1e-6);  // y down: t=0 high
      cv::Mat one(1, 1, CV_8U, cv::Scalar(static_cast<int>(255 * (1 - t))));
      cv::Mat col;
      cv::applyColorMap(one, col, cv::COLORMAP_VIRIDIS);
      c = col.at<cv::Vec3b>(0, 0);
    } else {
      c = colours[i];
    }
    for (int dv = 0; dv <= s; ++dv) {
      for (int du = 0; du <= s; ++du) {
        const int x = u + du, y = v + dv;
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
        if (pc.z() < zbuf.at<float>(y, x)) {
          zbuf.at<float>(y, x) = static_cast<float>(pc.z());
          image.at<cv::Vec3b>(y, x) = c;
        }
      }
    }
  }
  WriteThroughTemporary(png, [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string(), image)) throw IoError(png, 0, "cannot write the picture");
  });
}

}  // namespace devo
