#include "core/synth/frame_faults.h"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <sstream>
#include <utility>

#include "core/common/error.h"

namespace devo::synth {
namespace {

constexpr std::array<std::pair<FaultKind, const char*>, 5> kNames{
    {{FaultKind::kBlack, "black"},
     {FaultKind::kFreeze, "freeze"},
     {FaultKind::kExposure, "exposure"},
     {FaultKind::kBlur, "blur"},
     {FaultKind::kCorrupt, "corrupt"}}};

const char* Name(FaultKind kind) {
  for (const auto& [k, name] : kNames)
    if (k == kind) return name;
  return "?";
}

int ParseFrame(const std::string& text, const std::string& entry) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
    throw ConfigError("--faults", 0, fmt::format("'{}': '{}' is not a frame number", entry, text));
  }
  return value;
}

}  // namespace

std::vector<FrameFault> ParseFrameFaults(const std::string& spec, int frames) {
  std::vector<FrameFault> out;
  if (spec.empty()) return out;
  if (spec.back() == ',') {
    throw ConfigError("--faults", 0, fmt::format("'{}': ends in a comma", spec));
  }
  std::istringstream entries(spec);
  for (std::string entry; std::getline(entries, entry, ',');) {
    const auto at = entry.find('@');
    if (at == std::string::npos) {
      throw ConfigError("--faults", 0,
                        fmt::format("'{}': expected KIND@FRAME or KIND@FIRST-LAST", entry));
    }
    const std::string kind = entry.substr(0, at), range = entry.substr(at + 1);
    FrameFault f;
    bool known = false;
    for (const auto& [k, name] : kNames) {
      if (kind == name) {
        f.kind = k;
        known = true;
      }
    }
    if (!known) {
      throw ConfigError("--faults", 0,
                        fmt::format("'{}': unknown fault '{}' (black, freeze, exposure, blur, "
                                    "corrupt)",
                                    entry, kind));
    }
    const auto dash = range.find('-');
    f.first = ParseFrame(range.substr(0, dash), entry);
    f.last = dash == std::string::npos ? f.first : ParseFrame(range.substr(dash + 1), entry);
    if (f.first < 0 || f.last < f.first || f.last >= frames) {
      throw ConfigError(
          "--faults", 0,
          fmt::format("'{}': frames must satisfy 0 <= first <= last < {}", entry, frames));
    }
    if (f.kind == FaultKind::kFreeze && f.first == 0) {
      throw ConfigError("--faults", 0, fmt::format("'{}': a freeze starts after frame 0", entry));
    }
    out.push_back(f);
  }
  return out;
}

std::string FrameFaultsSpec(const std::vector<FrameFault>& faults) {
  std::string out;
  for (const FrameFault& f : faults) {
    if (!out.empty()) out += ",";
    out += f.first == f.last ? fmt::format("{}@{}", Name(f.kind), f.first)
                             : fmt::format("{}@{}-{}", Name(f.kind), f.first, f.last);
  }
  return out;
}

bool HasFault(const std::vector<FrameFault>& faults, FaultKind kind, int frame) {
  for (const FrameFault& f : faults)
    if (f.kind == kind && frame >= f.first && frame <= f.last) return true;
  return false;
}

}  // namespace devo::synth
