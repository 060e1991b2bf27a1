// Faults a camera and its recorder inflict on a sequence, injected by `devo synth --faults`
// so that a run can be measured against exact ground truth on frames that go wrong:
//   black@F        the sensor delivers a black frame (the camera keeps moving)
//   freeze@A-B     the camera stands still from frame A to B (the path resumes after B)
//   exposure@A-B   the exposure doubles (gain and bias x2, saturating) on frames A..B
//   blur@F         motion blur: a horizontal box of ~1/80 of the image width
//   corrupt@F      the frame's PNG files are truncated on disk (the image cannot be read)
// A spec is a comma-separated list of these; a single frame F is A-B with A = B.
#pragma once

#include <string>
#include <vector>

namespace devo::synth {

enum class FaultKind { kBlack, kFreeze, kExposure, kBlur, kCorrupt };

struct FrameFault {
  FaultKind kind = FaultKind::kBlack;
  int first = 0, last = 0;  ///< frames first..last, inclusive
};

/// Parses a spec such as "black@40,freeze@60-64"; throws ConfigError naming `--faults` and
/// the bad entry (unknown kind, malformed range, frames outside 0..frames-1).
std::vector<FrameFault> ParseFrameFaults(const std::string& spec, int frames);
/// The spec of `faults` (ParseFrameFaults' inverse).
std::string FrameFaultsSpec(const std::vector<FrameFault>& faults);
/// Whether `frame` has a fault of `kind`.
bool HasFault(const std::vector<FrameFault>& faults, FaultKind kind, int frame);

}  // namespace devo::synth
