// An inference-ready DevNet for DepthPoseModel::ReplaceNetwork (LibTorch; for the libraries
// that link it privately): what online adaptation hands the tracker between frames.
#pragma once

#include <memory>

#include "core/net/devnet.h"

namespace devo::net {

struct InferenceNetwork {
  DevNet model{nullptr};  ///< eval mode, encoders' BatchNorms folded
};

/// A copy of `trained` made ready for inference as DepthPoseModel::Load makes its own (eval
/// mode, the encoders' BatchNorms folded, channels-last where `channels_last`); `trained`
/// itself is not changed and can go on training.
std::unique_ptr<InferenceNetwork> MakeInferenceNetwork(DevNet& trained, bool channels_last);

/// Copies the depth and pose decoders of `trained` into `network`, whose encoders stay: an
/// update that trained the decoders alone reuses a retired network so (no copy or fold of the
/// encoders). `network` must not be in use.
void RefreshDecoders(DevNet& trained, InferenceNetwork& network);

}  // namespace devo::net
