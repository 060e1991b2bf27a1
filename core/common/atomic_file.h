// Crash-safe file output: everything devo writes goes to a temporary file beside the target,
// is flushed to disk, and is renamed over the target, so a crash leaves either the previous
// complete file or the new complete file, never half of one.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string_view>

namespace devo {

/// Writes `content` to `path` atomically (temporary file, fsync, rename, fsync of the folder).
/// Creates missing parent folders. Throws IoError naming `path` when anything fails.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

/// For writers that need a file name of their own (an image codec, a plotting library):
/// calls `write(tmp)` with a temporary path in the same folder that keeps the extension of
/// `path`, then syncs and renames it over `path`. If `write` throws, the temporary file is
/// removed and the target is untouched.
void WriteThroughTemporary(const std::filesystem::path& path,
                           const std::function<void(const std::filesystem::path& tmp)>& write);

/// Removes, in `dir` and the folders under it, the temporary files that another process (one
/// killed in the middle of a write) left behind; the targets they were meant for are intact.
/// Returns how many were removed. A missing `dir` has none.
size_t RemoveStaleTemporaries(const std::filesystem::path& dir);

}  // namespace devo
