// Import of Monodepth2-style PyTorch weights (encoder, depth, pose_encoder, pose), after
// tools/convert_pth.py has rewritten the .pth OrderedDicts as plain-dict .pt files.
//
// Key mapping (file: key -> devo parameter):
//   encoder.pt:      encoder.*            -> depth_encoder.encoder.*   (torchvision names)
//   depth.pt:        decoder.<i>.*        -> depth_decoder.decoder.<i>.*
//   pose_encoder.pt: encoder.*            -> pose_encoder.encoder.*
//   pose.pt:         net.<i>.*            -> pose_decoder.net.<i>.*
// Shapes that agree are copied. Where devo's tensor is larger along one axis it is copied
// into the leading part and the rest zeroed: the decoder's skip convolutions take the plane
// embedding as extra input channels (zero weights: the imported decoder ignores it at first),
// and the pose head has 8 outputs against Monodepth2's 12 (the first 6 are axis-angle and
// translation; a and b start at exp(0) = 1 and 0). Monodepth2's 1-channel disparity heads
// cannot become K-plane density heads: they are left as initialised, and reported.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/net/devnet.h"

namespace devo::net {

struct ImportReport {
  std::vector<std::string> copied;   ///< devo parameter names filled exactly
  std::vector<std::string> partial;  ///< filled in their leading part, rest zeroed
  std::vector<std::string> skipped;  ///< source keys not used, with the reason
  std::vector<std::string> files;    ///< the files read
};

/// Imports what `dir` holds (any of encoder.pt, depth.pt, pose_encoder.pt, pose.pt) into
/// `model`. Throws IoError naming the file when one is unreadable or holds no tensor dict.
ImportReport ImportMonodepth2Weights(const std::filesystem::path& dir, DevNet& model);

}  // namespace devo::net
