// Progress of long work (a sequence synthesis, a run, a training): on a terminal one line that
// updates in place with count, rate and ETA; elsewhere (CI, logs) a plain line every
// `log_every_s` seconds and at the end.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace devo {

class Progress {
 public:
  /// `total` items of work described by `label` ("frames", "steps").
  Progress(std::string label, size_t total, double log_every_s = 10.0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Marks `n` more items done.
  void Advance(size_t n = 1);
  /// Ends the display (also done by the destructor).
  void Finish();

  /// "12.3 frames/s, ETA 0:42" for `done` of `total` after `elapsed_s`; exposed for tests.
  static std::string Describe(size_t done, size_t total, double elapsed_s,
                              const std::string& label);

 private:
  void Print(bool final_line);

  std::string label_;
  size_t total_;
  size_t done_ = 0;
  double log_every_s_;
  bool terminal_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace devo
