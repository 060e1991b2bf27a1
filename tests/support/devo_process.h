// Runs the devo binary of the build (DevoBinary()) as a background process, its stdout and
// stderr into a file: for tests that run several devo processes at once.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/build_paths.h"

extern char** environ;

namespace devo::testing {

class DevoProcess {
 public:
  DevoProcess(const std::vector<std::string>& args, const std::filesystem::path& log) {
    std::vector<std::string> argv_s{DevoBinary()};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    argv.reserve(argv_s.size() + 1);
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    if (posix_spawn(&pid_, DevoBinary(), &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~DevoProcess() {
    if (pid_ > 0 && !done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
    }
  }
  DevoProcess(const DevoProcess&) = delete;
  DevoProcess& operator=(const DevoProcess&) = delete;

  bool started() const { return pid_ > 0; }
  void Signal(int sig) const { kill(pid_, sig); }
  /// Whether it has ended (without waiting).
  bool Finished() {
    if (!done_ && waitpid(pid_, &status_, WNOHANG) == pid_) done_ = true;
    return done_;
  }
  /// Waits at most `timeout_s`; true when it ended.
  bool Wait(double timeout_s) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!Finished()) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  /// The exit code (-1 while running or when killed by a signal).
  int code() const { return done_ && WIFEXITED(status_) ? WEXITSTATUS(status_) : -1; }
  bool killed_by_signal() const { return done_ && WIFSIGNALED(status_); }
  /// The wait status (valid once Finished()).
  int status() const { return status_; }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool done_ = false;
};

/// Waits until `path` exists, at most `timeout_s`.
inline bool WaitForFile(const std::filesystem::path& path, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!std::filesystem::exists(path)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace devo::testing
