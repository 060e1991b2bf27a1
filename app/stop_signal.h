// SIGINT / SIGTERM during a long command: the handler only records the signal; the command
// checks StopSignal() between frames (or steps), writes its state and partial outputs, and
// throws Stopped, which main() turns into exit code 128 + signal (130, 143).
#pragma once

#include <stdexcept>
#include <string>

namespace devo::app {

/// Installs the handlers (once; later calls do nothing).
void InstallStopHandlers();
/// The signal received since InstallStopHandlers (SIGINT, SIGTERM), or 0.
int StopSignal();
/// "SIGINT", "SIGTERM" or "signal N".
std::string SignalName(int signal);

class Stopped : public std::runtime_error {
 public:
  Stopped(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

}  // namespace devo::app
