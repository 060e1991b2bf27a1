#include "mapping/octree_file_check.h"

#include <string>

#include <fmt/format.h>

#include "core/common/error.h"
#include "core/common/text_parse.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

constexpr int kTreeDepth = 16;  // OctoMap's key depth: leaves are 16 levels below the root

// A bounded cursor over the node stream; every read is checked against the end.
class NodeStream {
 public:
  NodeStream(const fs::path& path, const std::string& bytes, size_t begin)
      : path_(path), bytes_(bytes), pos_(begin) {}

  unsigned char Byte() {
    Need(1);
    return static_cast<unsigned char>(bytes_[pos_++]);
  }
  void Skip(size_t n) {
    Need(n);
    pos_ += n;
  }
  size_t left() const { return bytes_.size() - pos_; }

  // .ot: node data of `data_bytes`, then one byte with a bit per allocated child.
  void FullNode(size_t data_bytes, int depth, size_t* nodes) {
    ++*nodes;
    Skip(data_bytes);
    const unsigned char children = Byte();
    if (children != 0 && depth == kTreeDepth) TooDeep();
    for (int i = 0; i < 8; ++i) {
      if ((children >> i) & 1U) FullNode(data_bytes, depth + 1, nodes);
    }
  }

  // .bt: two bytes of 2-bit child codes (0 none, 1 free leaf, 2 occupied leaf, 3 inner node);
  // inner children follow depth first in child order.
  void BinaryNode(int depth, size_t* nodes) {
    const unsigned char lo = Byte(), hi = Byte();
    int n_inner = 0;
    for (int i = 0; i < 8; ++i) {
      const unsigned code = ((i < 4 ? lo : hi) >> (2 * (i % 4))) & 3U;
      if (code != 0) ++*nodes;
      if (code == 3) ++n_inner;
    }
    if (n_inner > 0 && depth + 1 >= kTreeDepth) TooDeep();
    for (int k = 0; k < n_inner; ++k) BinaryNode(depth + 1, nodes);
  }

 private:
  void Need(size_t n) const {
    if (bytes_.size() - pos_ < n) {
      throw IoError(path_, 0,
                    fmt::format("truncated OctoMap file: the node data ends early (byte {} of {})",
                                bytes_.size(), pos_ + n));
    }
  }
  [[noreturn]] void TooDeep() const {
    throw IoError(path_, 0,
                  fmt::format("corrupt OctoMap file: nodes below the tree's {} levels (byte {})",
                              kTreeDepth, pos_));
  }

  const fs::path& path_;
  const std::string& bytes_;
  size_t pos_;
};

}  // namespace

OctreeFileInfo CheckOctreeFile(const fs::path& path) {
  return CheckOctreeBytes(path, ReadTextFile(path));
}

OctreeFileInfo CheckOctreeBytes(const fs::path& path, const std::string& bytes) {
  OctreeFileInfo info;
  info.binary = path.extension() == ".bt";
  const std::string magic = info.binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  // Header: the magic line, comments, "id T", "size N", "res R", then "data".
  size_t pos = 0;
  int line_no = 0;
  bool have_size = false, have_res = false, have_data = false;
  size_t declared = 0;
  while (pos < bytes.size() && line_no < 64 && !have_data) {
    const size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) break;
    std::string line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = end + 1;
    ++line_no;
    if (line_no == 1) {
      if (line.rfind(magic, 0) != 0) {
        throw IoError(path, 1,
                      fmt::format("not an OctoMap {} file (expected '{}')",
                                  info.binary ? ".bt" : ".ot", magic));
      }
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    if (line.rfind("id ", 0) == 0) {
      info.id = line.substr(3);
    } else if (line.rfind("size ", 0) == 0) {
      try {
        size_t used = 0;
        declared = std::stoull(line.substr(5), &used);
        have_size = used == line.size() - 5;
      } catch (const std::logic_error&) {
        have_size = false;
      }
      if (!have_size) throw IoError(path, line_no, "malformed 'size' in the OctoMap header");
    } else if (line.rfind("res ", 0) == 0) {
      have_res = true;
    } else if (line == "data") {
      have_data = true;
    } else {
      throw IoError(path, line_no, fmt::format("unexpected OctoMap header line '{}'", line));
    }
  }
  if (line_no == 0) throw IoError(path, 0, "empty map file");
  if (!have_data || !have_size || !have_res) {
    throw IoError(path, line_no,
                  "malformed OctoMap header: it needs 'size', 'res' and 'data' lines");
  }
  size_t data_bytes = 0;
  if (!info.binary) {
    if (info.id == "OcTree") {
      data_bytes = sizeof(float);
    } else if (info.id == "ColorOcTree") {
      data_bytes = sizeof(float) + 3;  // log-odds, then r, g, b
    } else {
      throw IoError(
          path, 0,
          fmt::format("unsupported octree type '{}' (devo reads OcTree and ColorOcTree)", info.id));
    }
  }
  NodeStream stream(path, bytes, pos);
  if (declared > 0) {
    if (info.binary) {
      info.nodes = 1;  // the root, whose children the first two bytes describe
      stream.BinaryNode(0, &info.nodes);
    } else {
      stream.FullNode(data_bytes, 0, &info.nodes);
    }
  }
  if (stream.left() != 0) {
    throw IoError(path, 0,
                  fmt::format("corrupt OctoMap file: {} bytes after the last node", stream.left()));
  }
  if (info.nodes != declared) {
    throw IoError(path, 0,
                  fmt::format("corrupt OctoMap file: {} nodes where its header declares {}",
                              info.nodes, declared));
  }
  return info;
}

}  // namespace devo
