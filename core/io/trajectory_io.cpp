#include "core/io/trajectory_io.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/text_parse.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

size_t ValuesPerLine(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kKitti:
      return 12;
    case TrajectoryFormat::kKittiIndexed:
      return 13;
    case TrajectoryFormat::kTum:
      return 8;
    case TrajectoryFormat::kAuto:
      break;
  }
  return 0;
}

TrajectoryFormat DetectFormat(size_t count, const fs::path& path, int line) {
  switch (count) {
    case 12:
      return TrajectoryFormat::kKitti;
    case 13:
      return TrajectoryFormat::kKittiIndexed;
    case 8:
      return TrajectoryFormat::kTum;
    default:
      break;
  }
  throw IoError(
      path, line,
      fmt::format("expected 12 (KITTI), 13 (indexed KITTI) or 8 (TUM) numbers, found {}", count));
}

Pose PoseFromRowMajor(const double* v) {
  Pose pose = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) pose(r, c) = v[r * 4 + c];
  }
  return pose;
}

Pose PoseFromTum(const std::vector<double>& v, const fs::path& path, int line) {
  // v = t tx ty tz qx qy qz qw
  Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
  const double norm = q.norm();
  if (!(norm > 1e-12)) throw IoError(path, line, "quaternion has zero length");
  q.coeffs() /= norm;
  return MakePose(q.toRotationMatrix(), Eigen::Vector3d(v[1], v[2], v[3]));
}

}  // namespace

std::string_view ToString(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto:
      return "auto";
    case TrajectoryFormat::kKitti:
      return "kitti";
    case TrajectoryFormat::kKittiIndexed:
      return "kitti-indexed";
    case TrajectoryFormat::kTum:
      return "tum";
  }
  return "?";
}

TrajectoryFormat ParseTrajectoryFormat(std::string_view name) {
  for (const auto f : {TrajectoryFormat::kAuto, TrajectoryFormat::kKitti,
                       TrajectoryFormat::kKittiIndexed, TrajectoryFormat::kTum}) {
    if (ToString(f) == name) return f;
  }
  throw ConfigError(
      "--format", 0,
      fmt::format("unknown trajectory format '{}' (auto, kitti, kitti-indexed, tum)", name));
}

TrajectoryFile ReadTrajectoryFile(const fs::path& path, const TrajectoryReadOptions& options) {
  return ParseTrajectoryText(ReadTextFile(path), path, options);
}

TrajectoryFile ParseTrajectoryText(std::string_view text_in, const fs::path& path,
                                   const TrajectoryReadOptions& options) {
  const std::vector<TextLine> lines = SplitLines(text_in);
  TrajectoryFile out;
  out.trajectory.source = path;
  TrajectoryFormat format = options.format;
  Trajectory& traj = out.trajectory;
  int blank_after_data = 0;
  double worst_orthonormality = 0.0;
  int first_off_line = 0;

  for (const TextLine& line : lines) {
    std::string_view text = line.text;
    if (IsBlank(text)) {
      if (!traj.empty()) blank_after_data = line.number;
      continue;
    }
    const size_t first = text.find_first_not_of(" \t");
    if (text[first] == '#') continue;  // TUM-style comment
    if (blank_after_data != 0 && format != TrajectoryFormat::kTum) {
      throw IoError(path, blank_after_data,
                    "blank line inside the trajectory (KITTI frames are matched by line)");
    }
    std::vector<double> v = ParseNumbers(text, path, line.number);
    if (format == TrajectoryFormat::kAuto) format = DetectFormat(v.size(), path, line.number);
    if (v.size() != ValuesPerLine(format)) {
      throw IoError(path, line.number,
                    fmt::format("expected {} numbers ({} format), found {}", ValuesPerLine(format),
                                ToString(format), v.size()));
    }
    Pose pose;
    if (format == TrajectoryFormat::kTum) {
      pose = PoseFromTum(v, path, line.number);
      if (!traj.timestamps_s.empty() && !(v[0] > traj.timestamps_s.back())) {
        throw IoError(path, line.number, "timestamps must be strictly increasing");
      }
      traj.timestamps_s.push_back(v[0]);
    } else {
      const double* values = v.data();
      if (format == TrajectoryFormat::kKittiIndexed) {
        const double index = v[0];
        if (index < 0 || index != std::floor(index) || index > 1e15) {
          throw IoError(path, line.number,
                        fmt::format("frame index {} is not a non-negative integer", index));
        }
        const auto id = static_cast<int64_t>(index);
        if (!traj.frame_indices.empty() && id <= traj.frame_indices.back()) {
          throw IoError(path, line.number, "frame indices must be strictly increasing");
        }
        traj.frame_indices.push_back(id);
        ++values;
      }
      pose = PoseFromRowMajor(values);
      const double err = OrthonormalityError(pose.topLeftCorner<3, 3>());
      if (err > options.orthonormal_tolerance) {
        if (out.off_orthonormal == 0) first_off_line = line.number;
        ++out.off_orthonormal;
        worst_orthonormality = std::max(worst_orthonormality, err);
      }
    }
    traj.world_from_cam.push_back(pose);
  }
  if (traj.empty()) throw IoError(path, 0, "no poses in file (empty trajectory)");
  out.format = format;
  if (out.off_orthonormal > 0) {
    log::Warn(fmt::format(
        "{}:{}: {} of {} rotation blocks are not orthonormal (|R^T R - I| up to {:.2e} > {:.0e}); "
        "evo would reject them",
        path.string(), first_off_line, out.off_orthonormal, traj.size(), worst_orthonormality,
        options.orthonormal_tolerance));
  }
  return out;
}

Trajectory ReadTrajectory(const fs::path& path, TrajectoryFormat format) {
  return ReadTrajectoryFile(path, {format}).trajectory;
}

namespace {

// A TUM timestamp: nine decimals (nanoseconds, as TUM and KITTI tools print them) where those
// read back as the same number, else the shortest text that does. Timestamps closer than a
// nanosecond stay apart, so whatever the reader took reads back (a fuzzed file found it).
std::string TimestampText(double t) {
  std::string text = fmt::format("{:.9f}", t);
  double back = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), back);
  if (r.ec != std::errc() || back != t) text = fmt::format("{}", t);
  return text;
}

}  // namespace

std::string FormatTrajectory(const Trajectory& trajectory, TrajectoryFormat format) {
  DEVO_CHECK(format != TrajectoryFormat::kAuto, "a concrete format is needed for writing");
  if (format == TrajectoryFormat::kTum && trajectory.timestamps_s.size() != trajectory.size()) {
    throw DataError("TUM output needs one timestamp per pose");
  }
  if (trajectory.has_frame_indices()) {
    DEVO_CHECK(trajectory.frame_indices.size() == trajectory.size(), "one index per pose");
  }
  fmt::memory_buffer buf;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const Pose& p = trajectory.world_from_cam[i];
    if (format == TrajectoryFormat::kTum) {
      Eigen::Quaterniond q(NearestRotation(p.topLeftCorner<3, 3>()));
      fmt::format_to(std::back_inserter(buf),
                     "{} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e} {:.9e}\n",
                     TimestampText(trajectory.timestamps_s[i]), p(0, 3), p(1, 3), p(2, 3), q.x(),
                     q.y(), q.z(), q.w());
      continue;
    }
    if (format == TrajectoryFormat::kKittiIndexed) {
      const int64_t id =
          trajectory.has_frame_indices() ? trajectory.frame_indices[i] : static_cast<int64_t>(i);
      fmt::format_to(std::back_inserter(buf), "{} ", id);
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        fmt::format_to(std::back_inserter(buf), "{:.9e}{}", p(r, c),
                       (r == 2 && c == 3) ? '\n' : ' ');
      }
    }
  }
  return fmt::to_string(buf);
}

void WriteTrajectory(const fs::path& path, const Trajectory& trajectory, TrajectoryFormat format) {
  WriteFileAtomically(path, FormatTrajectory(trajectory, format));
}

}  // namespace devo
