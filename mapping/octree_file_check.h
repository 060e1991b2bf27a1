// Structural check of an OctoMap file before OctoMap reads it. OctoMap's readers trust their
// input: on a truncated stream they go on with uninitialised child bits and recurse without a
// depth limit (OcTreeBaseImpl::readNodesRecurs, OccupancyOcTreeBase::readBinaryNode), which
// can overflow the stack. This walks the node stream with the tree's depth bound and the
// file's byte bound instead, so a corrupt or truncated file is an IoError, never a crash.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace devo {

struct OctreeFileInfo {
  bool binary = false;  ///< .bt (maximum-likelihood bits) rather than .ot (full node data)
  std::string id;       ///< the header's "id" (OcTree, ColorOcTree)
  size_t nodes = 0;     ///< nodes in the stream (matches the header's "size")
};

/// Validates `path` (.bt, or .ot of an OcTree or ColorOcTree) and returns what it holds;
/// throws IoError naming the file for a missing header field, an unknown tree type, a node
/// stream deeper than OctoMap's 16 levels, a stream that ends early, trailing bytes, or a node
/// count that disagrees with the header.
OctreeFileInfo CheckOctreeFile(const std::filesystem::path& path);
/// The same on the file's bytes already in memory (`path` names it in errors and tells .bt
/// from .ot), so that a reader checks and parses one read of the file.
OctreeFileInfo CheckOctreeBytes(const std::filesystem::path& path, const std::string& bytes);

}  // namespace devo
