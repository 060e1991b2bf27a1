#include "core/eval/alignment.h"

#include <fmt/format.h>

#include "core/common/error.h"

namespace devo {
namespace {

Eigen::Matrix3Xd PositionsOf(const std::vector<Pose>& poses) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(poses.size()));
  for (size_t i = 0; i < poses.size(); ++i)
    p.col(static_cast<Eigen::Index>(i)) = poses[i].topRightCorner<3, 1>();
  return p;
}

}  // namespace

std::string_view ToString(AlignMode mode) {
  switch (mode) {
    case AlignMode::kNone:
      return "none";
    case AlignMode::kSe3:
      return "se3";
    case AlignMode::kSim3:
      return "sim3";
    case AlignMode::kScale:
      return "scale";
  }
  return "?";
}

AlignMode ParseAlignMode(std::string_view name) {
  for (const auto m : {AlignMode::kNone, AlignMode::kSe3, AlignMode::kSim3, AlignMode::kScale}) {
    if (ToString(m) == name) return m;
  }
  throw ConfigError("--align", 0,
                    fmt::format("unknown alignment '{}' (none, se3, sim3, scale)", name));
}

Sim3 ComputeAlignment(const std::vector<Pose>& gt, const std::vector<Pose>& est, AlignMode mode) {
  DEVO_CHECK(gt.size() == est.size(), "alignment needs matched poses");
  switch (mode) {
    case AlignMode::kNone:
      return Sim3{};
    case AlignMode::kSe3:
      return AlignUmeyama(PositionsOf(est), PositionsOf(gt), false);
    case AlignMode::kSim3:
      return AlignUmeyama(PositionsOf(est), PositionsOf(gt), true);
    case AlignMode::kScale:
      return AlignScaleOnly(PositionsOf(est), PositionsOf(gt));
  }
  return Sim3{};
}

std::vector<Pose> ApplyAlignment(const Sim3& s, const std::vector<Pose>& poses) {
  std::vector<Pose> out;
  out.reserve(poses.size());
  for (const Pose& p : poses) {
    out.push_back(MakePose(s.rotation * p.topLeftCorner<3, 3>(),
                           s * Eigen::Vector3d(p.topRightCorner<3, 1>())));
  }
  return out;
}

}  // namespace devo
