#include "app/depth_items.h"

#include <algorithm>
#include <map>
#include <memory>
#include <tuple>

#include <fmt/format.h>

#include "core/common/error.h"
#include "core/io/image_io.h"
#include "core/io/kitti_odometry.h"
#include "core/io/kitti_raw.h"

namespace devo::app {
namespace fs = std::filesystem;
namespace {

std::vector<DepthItem> RawItems(const fs::path& root, const std::string& split) {
  std::vector<KittiRawFrameRef> refs;
  if (!split.empty()) {
    refs = ReadSplitFile(split);
  } else {
    for (const auto& date : fs::directory_iterator(root)) {
      if (!date.is_directory()) continue;
      for (const auto& drive : fs::directory_iterator(date.path())) {
        if (!drive.is_directory() ||
            drive.path().filename().string().find("_sync") == std::string::npos)
          continue;
        const std::string folder =
            (date.path().filename() / drive.path().filename()).generic_string();
        const KittiRawDrive d = KittiRawDrive::Open(drive.path(), 2);
        for (int f : d.frames()) {
          if (d.DepthPath(f)) refs.push_back({folder, f, 2});
        }
      }
    }
    std::sort(refs.begin(), refs.end(), [](const auto& a, const auto& b) {
      return std::tie(a.folder, a.frame) < std::tie(b.folder, b.frame);
    });
  }
  std::vector<DepthItem> items;
  std::map<std::pair<std::string, int>, std::shared_ptr<KittiRawDrive>> drives;
  for (const auto& ref : refs) {
    auto& d = drives[{ref.folder, ref.camera}];
    if (!d) d = std::make_shared<KittiRawDrive>(KittiRawDrive::Open(root / ref.folder, ref.camera));
    if (!d->DepthPath(ref.frame)) {
      throw IoError(root / ref.folder, 0,
                    fmt::format("frame {} has no projected depth PNG", ref.frame));
    }
    DepthItem item;
    const int f = ref.frame;
    item.image = [d, f] { return d->LoadImage(f); };
    item.depth = [d, f] { return d->LoadDepth(f); };
    item.camera = d->camera();
    items.push_back(std::move(item));
  }
  return items;
}

std::vector<DepthItem> SyntheticItems(const fs::path& root, std::vector<std::string> seqs,
                                      int every) {
  if (seqs.empty()) {
    for (const auto& e : fs::directory_iterator(root / "sequences")) {
      if (e.is_directory()) seqs.push_back(e.path().filename().string());
    }
    std::sort(seqs.begin(), seqs.end());
  }
  std::vector<DepthItem> items;
  for (const auto& id : seqs) {
    auto seq = std::make_shared<KittiOdometrySequence>(KittiOdometrySequence::Open(root, id));
    const fs::path depth_dir = seq->sequence_dir() / "depth_2";
    if (!fs::is_directory(depth_dir)) {
      throw IoError(depth_dir, 0, "no ground-truth depth (depth_2/) in this sequence");
    }
    for (size_t f = 0; f < seq->size(); f += static_cast<size_t>(every)) {
      DepthItem item;
      item.image = [seq, f] { return seq->LoadImage(f); };
      const fs::path dp = depth_dir / fmt::format("{:06d}.png", f);
      item.depth = [dp] { return ReadDepthPng(dp); };
      item.camera = seq->camera();
      items.push_back(std::move(item));
    }
  }
  return items;
}

}  // namespace

std::vector<DepthItem> DepthItems(const fs::path& data, const std::string& split,
                                  const std::vector<std::string>& seqs, int every) {
  if (every < 1) throw ConfigError("--every", 0, "must be at least 1");
  if (!fs::is_directory(data)) throw IoError(data, 0, "dataset folder not found");
  const bool synthetic = fs::is_directory(data / "sequences");
  std::vector<DepthItem> items =
      synthetic ? SyntheticItems(data, seqs, every) : RawItems(data, split);
  if (items.empty()) throw IoError(data, 0, "no frame with ground-truth depth found");
  return items;
}

}  // namespace devo::app
