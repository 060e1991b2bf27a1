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
//
// DevNet's released weights (its encoder, pose_encoder and pose files are Monodepth2's) carry
// the attention decoder of devnet-spec.md section 3 in depth.pt, stage i = 4..0 as
//   reduce<i>.weight, iconv<i>.conv.*, merge<i>.ca.fc.{0,2}.weight, merge<i>.conv_se.*,
//   disp<i>.0.conv.*                 -> depth_decoder.{reduce,iconv,merge,disp}.<4 - i>.*
// into a model with `decoder: released`. The released code's density channel 0 is the *far*
// plane (spec: "index 0 is the far plane"), devo's the near one: with
// ReleasedPlaneOrder::kFarToNear (the released code's default) every head's output channels
// and the next stage's 0.1 x sigma input channels are reversed, an exact reordering of the
// same network. Its plane placement and compositing order are not released (spec, open
// questions 1): devo renders the imported densities with its own planes, near to far.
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

/// The plane order of a released decoder's density channels.
enum class ReleasedPlaneOrder { kFarToNear, kNearToFar };

/// Imports what `dir` holds (any of encoder.pt, depth.pt, pose_encoder.pt, pose.pt) into
/// `model`. Throws IoError naming the file when one is unreadable or holds no tensor dict, or
/// when depth.pt holds DevNet's released decoder and `model` has the paper's (or the reverse).
ImportReport ImportMonodepth2Weights(const std::filesystem::path& dir, DevNet& model,
                                     ReleasedPlaneOrder order = ReleasedPlaneOrder::kFarToNear);

}  // namespace devo::net
