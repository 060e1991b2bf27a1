#include "core/eval/association.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/error.h"

namespace devo {

const char* ToString(MatchMethod method) {
  switch (method) {
    case MatchMethod::kLine:
      return "line";
    case MatchMethod::kIndex:
      return "index";
    case MatchMethod::kTimestamp:
      return "timestamp";
  }
  return "?";
}

Association Associate(const Trajectory& gt, const Trajectory& est, double max_time_diff_s,
                      bool by_timestamp) {
  Association a;
  if (est.has_frame_indices()) {
    a.method = MatchMethod::kIndex;
    for (size_t i = 0; i < est.size(); ++i) {
      const int64_t f = est.frame_indices[i];
      if (f >= static_cast<int64_t>(gt.size())) {
        throw IoError(est.source, 0,
                      fmt::format("frame index {} is beyond the ground truth ({} poses in {})", f,
                                  gt.size(), gt.source.string()));
      }
      a.gt.push_back(static_cast<size_t>(f));
      a.est.push_back(i);
      a.frames.push_back(f);
    }
    return a;
  }
  if (by_timestamp) {
    DEVO_CHECK(gt.has_timestamps() && est.has_timestamps(), "timestamps needed");
    a.method = MatchMethod::kTimestamp;
    // Both are strictly increasing: walk the ground truth once.
    size_t g = 0;
    for (size_t i = 0; i < est.size(); ++i) {
      const double t = est.timestamps_s[i];
      while (g + 1 < gt.size() &&
             std::fabs(gt.timestamps_s[g + 1] - t) <= std::fabs(gt.timestamps_s[g] - t)) {
        ++g;
      }
      if (std::fabs(gt.timestamps_s[g] - t) > max_time_diff_s) continue;
      if (!a.gt.empty() && a.gt.back() == g) continue;  // each ground-truth pose used once
      a.gt.push_back(g);
      a.est.push_back(i);
      a.frames.push_back(static_cast<int64_t>(a.frames.size()));
    }
    if (a.gt.empty()) {
      throw IoError(est.source, 0,
                    fmt::format("no timestamp matches the ground truth {} within {} s",
                                gt.source.string(), max_time_diff_s));
    }
    return a;
  }
  if (est.size() != gt.size()) {
    throw IoError(est.source, 0,
                  fmt::format("{} poses, but the ground truth {} has {} (KITTI files are matched "
                              "by line; write an indexed 13-number file to evaluate a subset)",
                              est.size(), gt.source.string(), gt.size()));
  }
  a.method = MatchMethod::kLine;
  for (size_t i = 0; i < gt.size(); ++i) {
    a.gt.push_back(i);
    a.est.push_back(i);
    a.frames.push_back(static_cast<int64_t>(i));
  }
  return a;
}

}  // namespace devo
