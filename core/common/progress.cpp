#include "core/common/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace devo {
namespace {

std::string Clock(double seconds) {
  const long long s = std::llround(seconds);
  if (s >= 3600) return fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
  return fmt::format("{}:{:02d}", s / 60, s % 60);
}

}  // namespace

Progress::Progress(std::string label, size_t total, double log_every_s)
    : label_(std::move(label)),
      total_(total),
      log_every_s_(log_every_s),
      terminal_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { Finish(); }

std::string Progress::Describe(size_t done, size_t total, double elapsed_s,
                               const std::string& label) {
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
  std::string out =
      fmt::format("{}/{} {} ({:.0f}%), {:.2f} {}/s", done, total, label,
                  total > 0 ? 100.0 * static_cast<double>(done) / total : 100.0, rate, label);
  if (done < total && rate > 0.0) {
    out += ", ETA " + Clock(static_cast<double>(total - done) / rate);
  } else {
    out += ", " + Clock(elapsed_s) + " elapsed";
  }
  return out;
}

void Progress::Advance(size_t n) {
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (terminal_ ? since >= 0.2 : since >= log_every_s_) {
    last_print_ = now;
    Print(false);
  }
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final_line) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string text = Describe(done_, total_, elapsed, label_);
  if (terminal_) {
    std::fprintf(stderr, "\r\033[K%s%s", text.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "progress: %s\n", text.c_str());
  }
  std::fflush(stderr);
}

}  // namespace devo
