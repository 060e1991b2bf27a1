// Error types and the contract check of devo.
//
// Bad input (a missing file, a malformed line, a wrong size, an unknown config key) throws a
// typed error that carries the path and, where there is one, the 1-based line; app/ prints
// its what() on one line and exits with code 2. A broken contract inside the code is a
// DEVO_CHECK, which throws ContractError: library code never calls exit or abort.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace devo {

/// Base of every error caused by what the user gave the program.
class InputError : public std::runtime_error {
 public:
  /// `line` is 1-based; 0 means the error concerns the file as a whole.
  InputError(std::filesystem::path path, int line, const std::string& message);

  const std::filesystem::path& path() const { return path_; }
  int line() const { return line_; }
  /// The message without the "path:line: " prefix.
  const std::string& message() const { return message_; }

 private:
  std::filesystem::path path_;
  int line_;
  std::string message_;
};

/// A file that is missing, unreadable, malformed or inconsistent with another.
class IoError : public InputError {
 public:
  using InputError::InputError;
};

/// A configuration or command-line value that is unknown or out of range.
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

/// Input that is well formed but cannot be processed (degenerate alignment, too few poses).
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Another process devo works with stopped or cannot be reached (a rank of a data-parallel
/// training that died, hung past the timeout, or never joined). app/ exits with code 3.
class PeerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A broken internal contract: a bug in devo, not in the user's input.
class ContractError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void ThrowContractError(const char* condition, const char* file, int line,
                                     const std::string& message);

}  // namespace devo

#define DEVO_CHECK(condition, message)                                       \
  do {                                                                       \
    if (!(condition)) {                                                      \
      ::devo::ThrowContractError(#condition, __FILE__, __LINE__, (message)); \
    }                                                                        \
  } while (false)
