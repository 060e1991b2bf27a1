#include "core/common/text_parse.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/common/error.h"

namespace devo {
namespace fs = std::filesystem;

std::string ReadTextFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path, 0, "file not found");
  if (fs::is_directory(path, ec)) throw IoError(path, 0, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, 0, "cannot open for reading");
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw IoError(path, 0, "read error");
  return content.str();
}

std::vector<TextLine> SplitLines(std::string_view content) {
  std::vector<TextLine> lines;
  int number = 0;
  size_t start = 0;
  while (start < content.size()) {
    size_t end = content.find('\n', start);
    if (end == std::string_view::npos) end = content.size();
    std::string_view text = content.substr(start, end - start);
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    lines.push_back({++number, std::string(text)});
    start = end + 1;
  }
  return lines;
}

std::vector<TextLine> ReadTextLines(const fs::path& path) { return SplitLines(ReadTextFile(path)); }

bool IsBlank(std::string_view text) {
  for (const char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

std::vector<double> ParseNumbers(std::string_view text, const fs::path& path, int line) {
  std::vector<double> values;
  size_t i = 0;
  const size_t n = text.size();
  while (true) {
    while (i < n && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= n) break;
    size_t j = i;
    while (j < n && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    const std::string_view token = text.substr(i, j - i);
    // from_chars rejects a leading '+', which some writers emit; accept it.
    std::string_view digits = token;
    if (digits.size() > 1 && digits.front() == '+') digits.remove_prefix(1);
    double value = 0.0;
    const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (result.ec == std::errc::result_out_of_range) {
      throw IoError(path, line, "value '" + std::string(token) + "' is out of range");
    }
    if (result.ec != std::errc() || result.ptr != digits.data() + digits.size()) {
      throw IoError(path, line, "'" + std::string(token) + "' is not a number");
    }
    if (!std::isfinite(value)) {
      throw IoError(path, line, "value '" + std::string(token) + "' is not finite");
    }
    values.push_back(value);
    i = j;
  }
  return values;
}

std::vector<double> ParseNumbersExactly(std::string_view text, size_t count, const fs::path& path,
                                        int line) {
  std::vector<double> values = ParseNumbers(text, path, line);
  if (values.size() != count) {
    std::ostringstream msg;
    msg << "expected " << count << " numbers, found " << values.size();
    throw IoError(path, line, msg.str());
  }
  return values;
}

}  // namespace devo
