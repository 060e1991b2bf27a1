#include "core/common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <regex>
#include <string>
#include <system_error>
#include <vector>

#include "core/common/error.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

fs::path TemporaryPathFor(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  // ".name.tmp-<pid>-<n>.ext": hidden, unique per process and call, same extension.
  const std::string stem = path.stem().string();
  const std::string ext = path.extension().string();
  return path.parent_path() / ("." + stem + ".tmp-" + std::to_string(::getpid()) + "-" +
                               std::to_string(counter++) + ext);
}

void EnsureParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw IoError(path, 0, "cannot create folder " + parent.string() + ": " + ec.message());
}

void SyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return;  // Best effort for folders on file systems that refuse it.
  ::fsync(fd);
  ::close(fd);
}

void Commit(const fs::path& tmp, const fs::path& path) {
  SyncPath(tmp, false);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::error_code ec;
    fs::remove(tmp, ec);
    throw IoError(path, 0, "cannot rename temporary file into place: " + why);
  }
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  SyncPath(parent, true);
}

// The pid in ".name.tmp-<pid>-<n>.ext" (TemporaryPathFor's names), or -1 when `name` is not
// such a temporary.
long TemporaryOwner(const std::string& name) {
  static const std::regex temporary(R"(\..+\.tmp-([0-9]+)-[0-9]+(\..*)?)");
  std::smatch m;
  if (!std::regex_match(name, m, temporary)) return -1;
  long pid = -1;
  const char* first = name.data() + m.position(1);
  const std::from_chars_result r = std::from_chars(first, first + m.length(1), pid);
  return r.ec == std::errc() ? pid : -1;  // beyond a long: no pid of ours
}

}  // namespace

void WriteFileAtomically(const fs::path& path, std::string_view content) {
  WriteThroughTemporary(path, [&](const fs::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr)
      throw IoError(path, 0, std::string("cannot open for writing: ") + std::strerror(errno));
    const size_t written = std::fwrite(content.data(), 1, content.size(), f);
    const bool ok = written == content.size() && std::fflush(f) == 0;
    const std::string why = std::strerror(errno);
    std::fclose(f);
    if (!ok) throw IoError(path, 0, "cannot write: " + why);
  });
}

void WriteThroughTemporary(const fs::path& path,
                           const std::function<void(const fs::path& tmp)>& write) {
  EnsureParent(path);
  const fs::path tmp = TemporaryPathFor(path);
  try {
    write(tmp);
    if (!fs::exists(tmp)) throw IoError(path, 0, "the writer produced no file");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  Commit(tmp, path);
}

size_t RemoveStaleTemporaries(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  const long self = static_cast<long>(::getpid());
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const long owner = TemporaryOwner(it->path().filename().string());
    if (owner >= 0 && owner != self) stale.push_back(it->path());
  }
  if (ec) throw IoError(dir, 0, "cannot list the folder: " + ec.message());
  for (const auto& p : stale) {
    fs::remove(p, ec);  // one already gone is not an error
    if (ec) throw IoError(p, 0, "cannot remove a stale temporary file: " + ec.message());
  }
  return stale.size();
}

}  // namespace devo
