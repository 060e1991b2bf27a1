// Strict parsing of the whitespace-separated numeric text files of the field (KITTI poses,
// calibration rows, times.txt, TUM trajectories). Every failure is an IoError naming the file
// and the 1-based line.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace devo {

/// One line of a text file with its 1-based number.
struct TextLine {
  int number = 0;
  std::string text;
};

/// Reads a whole file into memory. Throws IoError when it is missing, a folder, or unreadable.
std::string ReadTextFile(const std::filesystem::path& path);

/// Splits text into numbered lines; Windows line endings are accepted.
std::vector<TextLine> SplitLines(std::string_view content);

/// SplitLines(ReadTextFile(path)).
std::vector<TextLine> ReadTextLines(const std::filesystem::path& path);

/// True when the line holds nothing but whitespace.
bool IsBlank(std::string_view text);

/// Parses every whitespace-separated token of `text` as a finite double.
/// A token that is not a number, or is NaN or infinite, throws IoError(path, line).
std::vector<double> ParseNumbers(std::string_view text, const std::filesystem::path& path,
                                 int line);

/// As ParseNumbers, but also requires exactly `count` values.
std::vector<double> ParseNumbersExactly(std::string_view text, size_t count,
                                        const std::filesystem::path& path, int line);

}  // namespace devo
